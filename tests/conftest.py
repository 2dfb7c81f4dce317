"""Shared fixtures. Rendering is headless EGL and nothing may reach a model hub."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

import gymnasium as gym
import numpy as np
import pytest

import optimus_envs  # noqa: F401


@pytest.fixture
def stack_state_env():
    env = gym.make("Optimus/Stack-v0", obs_type="state")
    yield env
    env.close()


@pytest.fixture
def reset_stack_env(stack_state_env):
    """The state-observation Stack env, reset with seed 0."""
    stack_state_env.reset(seed=0)
    return stack_state_env


def hold_action(env) -> np.ndarray:
    """Zero motion with the gripper open."""
    action = np.zeros(env.action_space.shape, np.float32)
    action[-1] = -1.0
    return action


@pytest.fixture
def user_error(capsys):
    """``with user_error(pattern): main(...)``: the command ended on a user's mistake,
    with one line on stderr matching ``pattern`` and exit status 2."""
    import re
    from contextlib import contextmanager

    @contextmanager
    def expect(pattern: str):
        with pytest.raises(SystemExit) as exited:
            yield
        assert exited.value.code == 2, exited.value.code
        error = capsys.readouterr().err
        assert re.search(pattern, error), error
        assert "Traceback" not in error

    return expect
