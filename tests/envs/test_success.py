"""The success predicate on constructed stacked, toppled, held and misplaced states."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from optimus_envs.scripted import delta_pose_action, pick_and_place_waypoints, waypoint_actions
from optimus_envs.tasks.stack import OTHER_PLATFORM, TARGET_PLATFORM

from ..conftest import hold_action

TABLE_Z = 0.8


def _place(env, name, position, quat=(1.0, 0.0, 0.0, 0.0)):
    e = env.unwrapped
    address = e.index.object_qpos[e.index.object_slot(name)]
    e.data.qpos[address : address + 3] = position
    e.data.qpos[address + 3 : address + 7] = quat
    dof = e.index.object_dof[e.index.object_slot(name)]
    e.data.qvel[dof : dof + 6] = 0.0


def _settle(env, steps=15):
    e = env.unwrapped
    mujoco.mj_forward(e.model, e.data)
    info = {}
    for _ in range(steps):
        _, reward, terminated, _, info = env.step(hold_action(env))
    return reward, terminated, info


def _tower(env, names, x=0.5, y=0.0, base_z=TABLE_Z):
    z = base_z
    for name in names:
        h = 0.025 if name == "cube_0" else 0.02
        _place(env, name, (x, y, z + h + 1e-4))
        z += 2 * h


@pytest.fixture
def stack_env(reset_stack_env):
    return reset_stack_env


def test_stacked_blocks_succeed(stack_env):
    _tower(stack_env, ["cube_0", "cube_1"])
    reward, terminated, info = _settle(stack_env)
    assert info["is_success"] and terminated and reward == 0.0


def test_block_on_its_side_still_counts(stack_env):
    _tower(stack_env, ["cube_0"])
    side = (np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0)  # 90 degrees about x
    _place(stack_env, "cube_1", (0.505, 0.0, TABLE_Z + 0.05 + 0.02 + 1e-4), side)
    assert _settle(stack_env)[2]["is_success"]


def test_toppled_block_fails(stack_env):
    _tower(stack_env, ["cube_0"])
    # Centre beyond the base's edge: it tips off onto the table.
    _place(stack_env, "cube_1", (0.5 + 0.04, 0.0, TABLE_Z + 0.05 + 0.02 + 1e-4))
    _, terminated, info = _settle(stack_env, steps=30)
    assert not info["is_success"] and not terminated
    z = stack_env.unwrapped.oracle().object("cube_1").pose.position[2]
    assert z < TABLE_Z + 0.05  # it really fell


def test_blocks_side_by_side_fail(stack_env):
    _place(stack_env, "cube_0", (0.5, 0.0, TABLE_Z + 0.025))
    _place(stack_env, "cube_1", (0.5, 0.1, TABLE_Z + 0.02))
    assert not _settle(stack_env)[2]["is_success"]


def test_wrong_order_fails(stack_env):
    _tower(stack_env, ["cube_1", "cube_0"])
    assert not _settle(stack_env)[2]["is_success"]


def test_hovering_block_fails(stack_env):
    env = stack_env
    _tower(env, ["cube_0"])
    e = env.unwrapped
    _place(env, "cube_1", (0.5, 0.0, TABLE_Z + 0.2))
    mujoco.mj_fwdPosition(e.model, e.data)
    assert not e.is_success()  # in mid-air, not touching the base


def test_block_held_on_top_fails_until_released():
    env = gym.make("Optimus/Stack-v0", obs_type="state")
    env.reset(seed=1)
    e = env.unwrapped
    waypoints = pick_and_place_waypoints(e.oracle(), "cube_1", "cube_0")
    release = waypoints[6]
    info = {}
    for action in waypoint_actions(e, waypoints[:6]):
        env.step(action)
    # Lower it onto the base but keep squeezing.
    on_base = waypoints[5]
    for _ in range(10):
        down = on_base.position - np.array([0.0, 0.0, 0.004])
        _, _, terminated, _, info = env.step(delta_pose_action(e, down, on_base.rotation, 1.0))
        assert not info["is_success"] and not terminated
    assert e.oracle().held_object == "cube_1"
    for _ in range(10):
        _, _, terminated, _, info = env.step(
            delta_pose_action(e, release.position, release.rotation, -1.0)
        )
        if terminated:
            break
    assert info["is_success"]


def test_stack_three_needs_the_whole_tower():
    env = gym.make("Optimus/StackThree-v0", obs_type="state")
    env.reset(seed=0)
    _tower(env, ["cube_0", "cube_1"])
    _place(env, "cube_2", (0.4, 0.12, TABLE_Z + 0.02))
    assert not _settle(env)[2]["is_success"]
    _tower(env, ["cube_0", "cube_1", "cube_2"])
    assert _settle(env)[2]["is_success"]


def test_stack_adapt_needs_the_target_platform():
    env = gym.make("Optimus/StackAdapt-v0", obs_type="state")
    env.reset(seed=0)
    x, y_other = OTHER_PLATFORM.center[:2]
    _tower(env, ["cube_0", "cube_1"], x=x, y=y_other, base_z=OTHER_PLATFORM.top_z)
    assert not _settle(env)[2]["is_success"]
    x, y_target = TARGET_PLATFORM.center[:2]
    _tower(env, ["cube_0", "cube_1"], x=x, y=y_target, base_z=TARGET_PLATFORM.top_z)
    assert _settle(env)[2]["is_success"]


def test_tower_on_a_base_lying_on_its_side():
    env = gym.make("Optimus/StackThree-v0", obs_type="state")
    env.reset(seed=0)
    side = (np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0)  # 90 degrees about y
    _place(env, "cube_0", (0.5, 0.0, TABLE_Z + 0.025 + 1e-4))
    _place(env, "cube_1", (0.5, 0.0, TABLE_Z + 0.05 + 0.02 + 1e-4), side)
    _place(env, "cube_2", (0.5, 0.0, TABLE_Z + 0.09 + 0.02 + 1e-4), side)
    assert _settle(env)[2]["is_success"]
