"""Pinocchio, loading the exposed URDF, computes the same kinematics as the MuJoCo model."""

import gymnasium as gym
import mujoco
import numpy as np
import pinocchio as pin

import optimus_envs
from optimus_envs.robot import panda


def test_pinocchio_and_mujoco_forward_kinematics_agree():
    env = gym.make("Optimus/Stack-v0", obs_type="state")
    env.reset(seed=0)
    e = env.unwrapped
    world = e.oracle()
    assert world.robot.urdf_path == optimus_envs.panda_urdf_path()
    model = pin.buildModelFromUrdf(str(world.robot.urdf_path))
    data = model.createData()
    base = world.robot.base_pose.matrix()
    frames = {
        name: model.getFrameId(name) for name in ("panda_link7", "panda_hand", panda.TCP_BODY)
    }

    rng = np.random.default_rng(0)
    lower, upper = world.robot.joint_lower, world.robot.joint_upper
    mj_data = mujoco.MjData(e.model)
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(lower, upper)
        fingers = rng.uniform(0.0, 0.04, 2)
        mj_data.qpos[e.index.arm_qpos] = q
        mj_data.qpos[e.index.finger_qpos] = fingers
        mujoco.mj_kinematics(e.model, mj_data)
        pin.framesForwardKinematics(model, data, np.concatenate([q, fingers]))
        for name, frame_id in frames.items():
            mj = np.eye(4)
            body = e.model.body(name).id
            mj[:3, :3] = mj_data.xmat[body].reshape(3, 3)
            mj[:3, 3] = mj_data.xpos[body]
            pinocchio_world = base @ data.oMf[frame_id].homogeneous
            worst = max(worst, np.abs(pinocchio_world - mj).max())
    assert worst < 1e-9


def test_joint_limits_come_from_the_urdf():
    env = gym.make("Optimus/Stack-v0", obs_type="state")
    env.reset(seed=0)
    robot = env.unwrapped.oracle().robot
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    np.testing.assert_allclose(robot.joint_lower, model.lowerPositionLimit[:7])
    np.testing.assert_allclose(robot.joint_upper, model.upperPositionLimit[:7])
    np.testing.assert_allclose(robot.velocity_limits, model.velocityLimit[:7])
    assert np.all(robot.q >= robot.joint_lower) and np.all(robot.q <= robot.joint_upper)
