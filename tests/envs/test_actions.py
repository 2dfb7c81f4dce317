"""Bad actions fail loudly and change nothing; out-of-range actions are clipped."""

import gymnasium as gym
import numpy as np
import pytest


@pytest.fixture
def env(reset_stack_env):
    return reset_stack_env


@pytest.mark.parametrize(
    "action, message",
    [
        (np.zeros(6, np.float32), "shape"),
        (np.zeros((1, 7), np.float32), "shape"),
        (np.array([0, 0, np.nan, 0, 0, 0, 1], np.float32), "NaN"),
        (np.array([0, 0, 0, np.inf, 0, 0, 1], np.float32), "NaN or inf"),
        (np.array(["a"] * 7), "numeric"),
        ({"dx": 1.0}, "numeric"),
    ],
)
def test_bad_action_raises_and_leaves_state_untouched(env, action, message):
    before = env.unwrapped.get_sim_state()
    with pytest.raises(ValueError, match=message):
        env.step(action)
    assert np.array_equal(env.unwrapped.get_sim_state(), before)


def test_out_of_range_actions_are_clipped(env):
    start = env.unwrapped.get_sim_state()
    big = np.array([3.0, -2.0, 5.0, 0.0, 7.0, -9.0, 4.0])
    after_big = env.step(big)[0]
    env.reset(options={"sim_state": start})
    after_clipped = env.step(np.clip(big, -1, 1))[0]
    assert np.array_equal(after_big["agent_pos"], after_clipped["agent_pos"])


def test_lists_and_float64_are_accepted_and_act_as_float32(env):
    start = env.unwrapped.get_sim_state()
    command = [0.2, -0.1, 0.0, 0.0, 0.1, 0.0, 1.0]
    results = []
    for action in (command, np.array(command, np.float64), np.array(command, np.float32)):
        env.reset(options={"sim_state": start})
        results.append(env.step(action)[0]["agent_pos"])
    assert np.array_equal(results[0], results[1])
    assert np.allclose(results[1], results[2], atol=1e-6)
    assert not np.allclose(results[2], env.reset(options={"sim_state": start})[0]["agent_pos"])


def test_calls_before_reset_fail_clearly():
    env = gym.make("Optimus/Stack-v0", obs_type="state").unwrapped
    for call in (lambda: env.step(np.zeros(7)), env.oracle, env.get_sim_state):
        with pytest.raises(gym.error.ResetNeeded, match="reset"):
            call()
