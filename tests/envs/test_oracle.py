"""The oracle's WorldState and the planners' private collision world."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from optimus_envs.robot.panda import HOME_ARM_QPOS
from optimus_envs.world_state import Pose, WorldState


@pytest.fixture
def env():
    env = gym.make("Optimus/StackAdapt-v0", obs_type="state")
    env.reset(seed=2)
    yield env.unwrapped
    env.close()


def test_world_state_describes_the_scene(env):
    world = env.oracle()
    assert isinstance(world, WorldState) and world.task == "StackAdapt"
    assert world.goal == (
        ("On", "cube_0", "platform_target"),
        ("On", "cube_1", "cube_0"),
    )
    assert [o.name for o in world.objects] == ["cube_0", "cube_1"]
    np.testing.assert_allclose(world.object("cube_0").geometry.half_extents, 0.025)
    np.testing.assert_allclose(world.object("cube_1").geometry.half_extents, 0.02)
    assert world.object("cube_0").mass == pytest.approx(0.125)
    assert {s.name for s in world.surfaces} == {"table", "platform_target", "platform_other"}
    assert world.surface("table").top_z == pytest.approx(0.8)
    np.testing.assert_allclose(world.robot.q, HOME_ARM_QPOS, atol=1e-6)
    assert world.robot.urdf_path.is_file()
    assert world.held_object is None
    # The state vector and the oracle agree.
    state = env.environment_state()
    np.testing.assert_allclose(state[:3], world.object("cube_0").pose.position)
    np.testing.assert_allclose(state[3:7], world.object("cube_0").pose.quaternion)


def test_world_state_is_immutable(env):
    world = env.oracle()
    with pytest.raises(dataclasses.FrozenInstanceError):
        world.task = "other"  # type: ignore[misc]
    with pytest.raises(ValueError):
        world.robot.q[0] = 1.0
    with pytest.raises(ValueError):
        world.objects[0].pose.position[0] = 1.0
    with pytest.raises(KeyError, match="cube_9"):
        world.object("cube_9")


def test_pose_rejects_non_unit_quaternions():
    with pytest.raises(ValueError, match="unit"):
        Pose(np.zeros(3), np.zeros(4))


def test_collision_world_is_private(env):
    before = env.get_sim_state()
    world = env.collision_world()
    world.set_arm_q(HOME_ARM_QPOS + 0.3)
    world.set_object_pose("cube_1", np.array([0.0, 0.0, 2.0]), np.array([1.0, 0, 0, 0]))
    assert np.array_equal(env.get_sim_state(), before)
    assert world.model is not env.model and world.data is not env.data


def test_collision_world_finds_contacts(env):
    world = env.collision_world()
    resting = [(c, p) for c in ("cube_0", "cube_1") for p in ("platform_target", "platform_other")]
    assert not world.in_collision(allowed=resting)
    # Sweep the TCP down into the table: the hand must collide with it.
    q = HOME_ARM_QPOS.copy()
    q[1] += 0.9
    world.set_arm_q(q)
    hits = {frozenset((c.entity_a, c.entity_b)) for c in world.contacts() if c.distance < 0}
    assert any("table" in pair for pair in hits)
    assert world.in_collision()


def _in_tcp_frame(world, name):
    return np.linalg.solve(world.tcp_pose().matrix(), world.object_pose(name).matrix())


def test_attached_object_follows_the_hand(env):
    world = env.collision_world()
    grasp = world.tcp_pose()
    world.set_object_pose("cube_1", grasp.position, grasp.quaternion)
    world.attach("cube_1")
    assert world.attached_object == "cube_1"
    relative = _in_tcp_frame(world, "cube_1")
    q = HOME_ARM_QPOS.copy()
    q[[0, 5, 6]] += [0.4, -0.3, 1.0]
    world.set_arm_q(q)
    np.testing.assert_allclose(_in_tcp_frame(world, "cube_1"), relative, atol=1e-9)
    assert np.linalg.norm(world.object_pose("cube_1").position - grasp.position) > 0.05
    world.detach()
    world.set_arm_q(HOME_ARM_QPOS)
    assert world.attached_object is None
    assert np.linalg.norm(world.object_pose("cube_1").position - grasp.position) > 0.05


def test_collision_queries_can_be_limited_to_some_entities(env):
    world = env.collision_world()
    # Push cube_1 into cube_0: a collision, but not one that involves the robot.
    pose = world.object_pose("cube_0")
    world.set_object_pose("cube_1", pose.position + np.array([0.03, 0, 0]), pose.quaternion)
    assert world.in_collision()
    robot = world.entity_ids(world.robot_entities)
    assert not world.in_collision(involving=robot)
    assert world.in_collision(involving=world.entity_ids(["cube_1"]))
