"""Seeded resets are reproducible and simulator states restore bitwise."""

import gymnasium as gym
import numpy as np
import pytest

import optimus_envs


def _flatten(obs) -> list[np.ndarray]:
    arrays = [obs["agent_pos"]]
    if "environment_state" in obs:
        arrays.append(obs["environment_state"])
    for name in sorted(obs.get("pixels", {})):
        arrays.append(obs["pixels"][name])
    return arrays


def _identical(a, b) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(_flatten(a), _flatten(b), strict=True))


@pytest.mark.parametrize("env_id", optimus_envs.ENV_IDS)
def test_same_seed_same_scene_different_seed_different_scene(env_id):
    env = gym.make(env_id, obs_type="state")
    first, _ = env.reset(seed=7)
    env.step(env.action_space.sample())
    again, _ = env.reset(seed=7)
    other, _ = env.reset(seed=8)
    assert _identical(first, again)
    assert not np.allclose(first["environment_state"], other["environment_state"])
    env.close()


def test_restore_is_bitwise_and_replays_identically():
    env = gym.make("Optimus/StackThree-v0", obs_type="pixels_agent_pos_state")
    rng = np.random.default_rng(0)
    env.reset(seed=3)
    for action in rng.uniform(-1, 1, (15, 7)):
        env.step(action)
    saved = env.unwrapped.get_sim_state()
    assert saved.dtype == np.float64 and saved.ndim == 1
    observation_at_save = env.unwrapped._observation()

    actions = rng.uniform(-1, 1, (20, 7))
    first = [env.step(a)[0] for a in actions]

    # Scramble the env first so nothing leaks from the previous episode.
    env.reset(seed=99)
    restored, _info = env.reset(options={"sim_state": saved})
    assert _identical(restored, observation_at_save)
    assert np.array_equal(env.unwrapped.get_sim_state(), saved)
    second = [env.step(a)[0] for a in actions]
    assert all(_identical(a, b) for a, b in zip(first, second, strict=True))
    env.close()


def test_restore_into_a_fresh_env_instance():
    env_a = gym.make("Optimus/StackAdapt-v0", obs_type="state")
    env_a.reset(seed=5)
    for _ in range(5):
        env_a.step(env_a.action_space.sample())
    state = env_a.unwrapped.get_sim_state()
    env_b = gym.make("Optimus/StackAdapt-v0", obs_type="state")
    obs_b, _ = env_b.reset(options={"sim_state": state})
    assert np.array_equal(obs_b["environment_state"], env_a.unwrapped.environment_state())
    action = np.full(7, 0.3, np.float32)
    assert _identical(env_a.step(action)[0], env_b.step(action)[0])


def test_bad_sim_state_is_rejected():
    env = gym.make("Optimus/Stack-v0", obs_type="state")
    env.reset(seed=0)
    state = env.unwrapped.get_sim_state()
    with pytest.raises(ValueError, match="shape"):
        env.reset(options={"sim_state": state[:-1]})
    corrupt = state.copy()
    corrupt[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        env.reset(options={"sim_state": corrupt})
    with pytest.raises(ValueError, match="Unknown reset options"):
        env.reset(options={"sim_sate": state})
    five = gym.make("Optimus/StackFive-v0", obs_type="state")
    with pytest.raises(ValueError, match="same env id"):
        five.reset(options={"sim_state": state})
