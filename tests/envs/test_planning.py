"""The planner's interface (optimus_envs.planning) on real envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import optimus_envs
from optimus_envs.planning import ActionScales, PlanningEnv, WorldState, planning_env


@pytest.mark.parametrize("control_mode", ["ee_delta_pose", "joint_delta_position"])
def test_an_optimus_env_offers_the_planning_interface(control_mode):
    env = optimus_envs.make("Optimus/Stack-v0", obs_type="state", control_mode=control_mode)
    try:
        env.reset(seed=0)
        base = planning_env(env)
        assert base is env.unwrapped and isinstance(base, PlanningEnv)
        assert isinstance(base.oracle(), WorldState)
        scales = base.action_scales()
        assert isinstance(scales, ActionScales) and scales.control_mode == control_mode
        if control_mode == "ee_delta_pose":
            assert scales.max_translation > 0 and scales.max_rotation > 0
            assert scales.max_joint_step is None
        else:
            assert scales.max_joint_step.shape == (7,) and np.all(scales.max_joint_step > 0)
        assert np.array_equal(base.tcp_position(), base.oracle().robot.eef_pose.position)
    finally:
        env.close()


def test_action_scales_convert_one_unit_of_action_to_that_much_motion():
    """A unit x action moves the controller's reference by max_translation."""
    env = optimus_envs.make("Optimus/Stack-v0", obs_type="state")
    try:
        env.reset(seed=0)
        base = planning_env(env)
        before = base.control_reference()[:3, 3].copy()
        action = np.zeros(7, np.float32)
        action[0], action[-1] = 1.0, -1.0
        env.step(action)
        moved = base.control_reference()[:3, 3] - before
        assert moved[0] == pytest.approx(base.action_scales().max_translation, rel=0.05)
    finally:
        env.close()


def test_other_envs_are_refused_with_the_fix():
    env = gym.make("CartPole-v1")
    with pytest.raises(optimus_envs.OptimusEnvError, match=r"optimus_envs.make") as raised:
        planning_env(env)
    assert isinstance(raised.value, TypeError)
    env.close()


def test_the_model_token_changes_exactly_when_the_model_does():
    """PickPlace-19 switches MuJoCo models with the episode's object."""
    env = optimus_envs.make("Optimus/PickPlace-19-v0", obs_type="state")
    try:
        base = planning_env(env)
        env.reset(seed=0)
        variants = {base.variant}
        for seed in range(1, 6):
            token, variant = base.model_token, base.variant
            env.reset(seed=seed)
            variants.add(base.variant)
            assert (base.model_token != token) == (base.variant != variant)
        assert len(variants) > 1, "the seeds drew one object only"
    finally:
        env.close()
