"""The ``environment_state`` layout: poses, offsets from the TCP, pairwise offsets."""

import gymnasium as gym
import numpy as np
import pytest

from optimus_envs.object_state import object_state, object_state_dim, object_state_names


def test_layout_for_three_objects():
    positions = np.array([[0.1, 0.2, 0.3], [0.4, 0.6, 0.9], [-1.0, 0.0, 2.0]])
    quaternions = np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))
    tcp = np.array([0.5, -0.5, 1.0])
    state = object_state(positions, quaternions, tcp)
    names = object_state_names(["a", "b", "c"])
    assert state.shape == (object_state_dim(3),) == (len(names),) == (39,)
    entry = dict(zip(names, state, strict=True))
    assert entry["b_y"] == pytest.approx(0.6)
    assert entry["b_qw"] == pytest.approx(1.0)
    assert entry["c_from_tcp_dz"] == pytest.approx(1.0)
    assert entry["b_from_a_dx"] == pytest.approx(0.3)
    assert entry["c_from_b_dy"] == pytest.approx(-0.6)
    assert entry["c_from_a_dz"] == pytest.approx(1.7)


def test_a_single_object_has_no_pairs():
    assert object_state_names(["obj"])[-1] == "obj_from_tcp_dz"
    assert object_state_dim(1) == 10


def test_bad_shapes_fail():
    with pytest.raises(ValueError, match=r"\(n, 3\) positions"):
        object_state(np.zeros((2, 3)), np.zeros((3, 4)), np.zeros(3))


def test_stack_env_offsets_match_its_own_poses_and_tcp():
    env = gym.make("Optimus/Stack-v0", obs_type="state")
    try:
        obs, _ = env.reset(seed=3)
        for _ in range(5):
            obs, *_ = env.step(env.action_space.sample())
        state, tcp = obs["environment_state"], obs["agent_pos"][:3]
        assert env.observation_space["environment_state"].contains(state)
        names = object_state_names([o.name for o in env.unwrapped.task.objects])
        entry = dict(zip(names, state, strict=True))
        cube_0 = np.array([entry[f"cube_0_{a}"] for a in "xyz"])
        cube_1 = np.array([entry[f"cube_1_{a}"] for a in "xyz"])
        from_tcp = np.array([entry[f"cube_1_from_tcp_d{a}"] for a in "xyz"])
        np.testing.assert_allclose(from_tcp, cube_1 - tcp, atol=1e-6)
        pair = np.array([entry[f"cube_1_from_cube_0_d{a}"] for a in "xyz"])
        np.testing.assert_allclose(pair, cube_1 - cube_0, atol=1e-12)
    finally:
        env.close()
