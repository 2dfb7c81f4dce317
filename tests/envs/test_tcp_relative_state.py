"""``tcp_relative_state``: each object's position minus the TCP's, after the poses."""

import numpy as np
import pytest

import optimus_envs


@pytest.mark.parametrize("env_id", ["Optimus/Stack-v0", "Optimus/PickPlace-1-v0"])
def test_the_state_ends_with_each_object_minus_the_tcp(env_id):
    plain = optimus_envs.make(env_id, obs_type="state")
    relative = optimus_envs.make(env_id, obs_type="state", tcp_relative_state=True)
    count = len(relative.unwrapped.task.objects)
    assert relative.observation_space["environment_state"].shape == (10 * count,)
    obs_plain, _ = plain.reset(seed=5)
    obs, _ = relative.reset(seed=5)
    action = np.zeros(relative.action_space.shape, np.float32)
    action[:3] = (0.3, -0.2, 0.4)  # move the TCP, so that the offsets change
    for _ in range(3):
        obs_plain, *_ = plain.step(action)
        obs, *_ = relative.step(action)
    assert relative.observation_space.contains(obs)
    state = obs["environment_state"]
    # The poses are unchanged: the same scene and trajectory as without the option.
    np.testing.assert_array_equal(state[: 7 * count], obs_plain["environment_state"])
    positions = state[: 7 * count].reshape(count, 7)[:, :3]
    tcp = relative.unwrapped.data.xpos[relative.unwrapped.index.tcp_body]
    np.testing.assert_allclose(state[7 * count :].reshape(count, 3), positions - tcp, atol=1e-12)
    np.testing.assert_allclose(tcp, obs["agent_pos"][:3], atol=1e-6)


def test_the_default_state_is_the_poses_alone():
    env = optimus_envs.make("Optimus/Stack-v0", obs_type="state")
    assert env.observation_space["environment_state"].shape == (14,)


def test_the_option_without_a_state_observation_fails_early():
    with pytest.raises(ValueError, match="has none"):
        optimus_envs.make("Optimus/Stack-v0", obs_type="pixels_agent_pos", tcp_relative_state=True)
