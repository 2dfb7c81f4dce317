"""The controllers achieve what they are commanded.

Tolerances: after one delta step and then holding still for ten steps, the TCP is within
2 mm and 0.02 rad of the commanded pose (the servo settles; deltas are anchored on the
reference pose, so lag never becomes drift). Joint control reaches commanded joint deltas
within 5 mrad.
"""

import gymnasium as gym
import mink
import numpy as np
import pytest

from optimus_envs.robot.panda import HOME_ARM_QPOS

POSITION_TOLERANCE = 0.002
ROTATION_TOLERANCE = 0.02


def _tcp(env):
    e = env.unwrapped
    return e.data.xpos[e.index.tcp_body].copy(), e.data.xmat[e.index.tcp_body].reshape(3, 3).copy()


@pytest.mark.parametrize(
    "delta",
    [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.5, -0.5, 0.0, 0.0, 0.0],
        [-0.3, 0.2, 0.4, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, 0.3, -0.2, 0.0],
        [0.4, 0.0, 0.2, 0.0, 0.0, -0.6],
    ],
)
def test_task_space_delta_is_achieved(stack_state_env, delta):
    env = stack_state_env
    env.reset(seed=0)
    p0, r0 = _tcp(env)
    env.step(np.array([*delta, -1.0]))
    for _ in range(10):
        env.step(np.array([0, 0, 0, 0, 0, 0, -1.0]))
    p1, r1 = _tcp(env)
    commanded_translation = np.array(delta[:3]) * 0.05
    commanded_rotation = mink.SO3.exp(np.array(delta[3:]) * 0.5).as_matrix() @ r0
    assert np.linalg.norm(p1 - p0 - commanded_translation) < POSITION_TOLERANCE
    rotation_error = mink.SO3.from_matrix(r1 @ commanded_rotation.T).log()
    assert np.linalg.norm(rotation_error) < ROTATION_TOLERANCE


def test_sustained_motion_tracks_a_line(stack_state_env):
    """Twenty 1 cm steps move 20 cm in a straight line."""
    env = stack_state_env
    env.reset(seed=0)
    p0, _ = _tcp(env)
    deviations = []
    for k in range(1, 21):
        env.step(np.array([0.0, 0.2, 0.0, 0, 0, 0, -1.0]))
        p, _ = _tcp(env)
        deviations.append(abs(p[0] - p0[0]) + abs(p[2] - p0[2]))
        assert abs((p - p0)[1] - 0.01 * k) < 0.01  # within 1 cm of the line's progress
    for _ in range(5):
        env.step(np.array([0, 0, 0, 0, 0, 0, -1.0]))
    p, _ = _tcp(env)
    assert np.linalg.norm(p - p0 - [0, 0.2, 0]) < POSITION_TOLERANCE
    assert max(deviations) < 0.005


def test_joint_delta_is_achieved():
    env = gym.make("Optimus/Stack-v0", obs_type="state", control_mode="joint_delta_position")
    env.reset(seed=0)
    e = env.unwrapped
    action = np.array([0.5, -0.3, 0.2, 0.4, -0.5, 0.3, 0.6, -1.0])
    env.step(action)
    for _ in range(10):
        env.step(np.array([0.0] * 7 + [-1.0]))
    expected = HOME_ARM_QPOS + action[:7] * e.velocity_limits * 0.05
    assert np.abs(e.data.qpos[e.index.arm_qpos] - expected).max() < 5e-3


def test_gripper_is_binary(stack_state_env):
    env = stack_state_env
    env.reset(seed=0)
    e = env.unwrapped
    for command in (0.01, 1.0):  # any positive value closes fully
        env.reset(seed=0)
        for _ in range(12):
            env.step(np.array([0, 0, 0, 0, 0, 0, command]))
        assert e.data.qpos[e.index.finger_qpos].max() < 1e-3
    for _ in range(12):
        env.step(np.array([0, 0, 0, 0, 0, 0, 0.0]))  # zero opens
    assert e.data.qpos[e.index.finger_qpos].min() > 0.039
