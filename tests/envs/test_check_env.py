"""Gymnasium's own API checker on every registered id and observation type."""

import warnings

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

import optimus_envs
from optimus_envs.env import OBS_TYPES


@pytest.mark.parametrize("obs_type", OBS_TYPES)
@pytest.mark.parametrize("env_id", optimus_envs.ENV_IDS)
def test_check_env(env_id, obs_type):
    env = gym.make(env_id, obs_type=obs_type, render_mode="rgb_array", render_size=(96, 128))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # A checker warning is a failure here.
        check_env(env.unwrapped, skip_render_check=False)
    env.close()


def test_check_env_joint_control():
    env = gym.make("Optimus/Stack-v0", obs_type="state", control_mode="joint_delta_position")
    check_env(env.unwrapped)
    assert env.action_space.shape == (8,)
    env.close()
