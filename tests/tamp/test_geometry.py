"""The streams' geometry: IK, grasps, placements, collision-free motions and retiming."""

import time

import numpy as np
import pytest

from optimus_envs.world_state import BoxGeometry
from optimus_tamp.geometry.collision import CollisionChecker
from optimus_tamp.geometry.grasps import box_grasps, rank_grasps
from optimus_tamp.geometry.kinematics import IKConfig
from optimus_tamp.geometry.motion import MotionConfig, plan_motion
from optimus_tamp.geometry.placements import SupportGeometry, placement_poses, top_face_z
from optimus_tamp.geometry.timing import retime, smooth_and_retime
from optimus_tamp.geometry.transforms import rotation_angle


def test_ik_solutions_reach_their_targets_by_fk(scene, stack_env):
    kinematics = scene.kinematics
    seed = stack_env.oracle().robot.q
    rng = np.random.default_rng(0)
    solved = 0
    for _ in range(50):
        target = kinematics.fk(rng.uniform(scene.lower, scene.upper))
        q = kinematics.ik(target, seed, IKConfig(), rng)
        if q is None:
            continue
        solved += 1
        assert np.all(q >= scene.lower - 1e-12) and np.all(q <= scene.upper + 1e-12)
        reached = kinematics.fk(q)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-4
        assert rotation_angle(reached[:3, :3], target[:3, :3]) < 1e-4
    assert solved >= 35  # arbitrary poses, some near the workspace boundary


def test_ik_stays_close_to_its_seed(scene, stack_env):
    """Small target changes give small joint changes: no jumps to other IK branches."""
    kinematics = scene.kinematics
    seed = stack_env.oracle().robot.q
    target = kinematics.fk(seed)
    target[:3, 3] += [0.03, -0.02, -0.05]
    q = kinematics.ik(target, seed)
    assert q is not None and np.abs(q - seed).max() < 0.3


def test_straight_line_keeps_the_tcp_on_the_segment(scene, stack_env):
    kinematics = scene.kinematics
    start = stack_env.oracle().robot.q
    goal = kinematics.fk(start)
    goal[:3, 3] -= [0.0, 0.0, 0.12]
    path = kinematics.straight_line(start, goal, step=0.01)
    assert path is not None and len(path) >= 12
    start_xy = kinematics.fk(start)[:3, 3][:2]
    for q in path:
        assert np.linalg.norm(kinematics.fk(q)[:3, 3][:2] - start_xy) < 1e-4
    assert np.linalg.norm(kinematics.fk(path[-1])[:3, 3] - goal[:3, 3]) < 1e-4


def test_box_grasps_and_their_ranking():
    cube = np.full(3, 0.02)
    grasps = box_grasps(cube)
    assert len(grasps) == 24  # 6 faces x 2 finger axes x 2 hand flips
    assert all(g.width == pytest.approx(0.04) for g in grasps)
    assert box_grasps(np.array([0.05, 0.02, 0.02])) != grasps  # too wide along x: fewer
    assert len(box_grasps(np.array([0.05, 0.02, 0.02]))) < 24
    object_pose = np.eye(4)
    reference = np.eye(4)
    reference[:3, :3] = np.diag([1.0, -1.0, -1.0])  # pointing down
    best = rank_grasps(grasps, object_pose, reference)[0]
    tcp = object_pose @ best.tcp_in_object
    assert tcp[2, 2] == pytest.approx(-1.0)  # top-down first
    assert rotation_angle(tcp[:3, :3], reference[:3, :3]) < 1e-9  # and no wrist turn


def test_placements_on_a_block_are_centred_and_aligned():
    block_pose = np.eye(4)
    block_pose[:3, 3] = [0.5, 0.1, 0.825]
    c, s = np.cos(0.3), np.sin(0.3)
    block_pose[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    support = SupportGeometry("cube_0", block_pose, np.full(3, 0.025), True)
    rng = np.random.default_rng(0)
    poses = list(placement_poses(np.eye(3), BoxGeometry(np.full(3, 0.02)), support, rng, count=4))
    assert len(poses) == 4
    for pose in poses:
        np.testing.assert_allclose(pose[:2, 3], [0.5, 0.1])
        assert pose[2, 3] == pytest.approx(top_face_z(support) + 0.02 + 0.003)
        yaw = np.arctan2(pose[1, 0], pose[0, 0])
        assert abs(((yaw - 0.3) + np.pi / 4) % (np.pi / 2) - np.pi / 4) < 1e-9


def test_placements_on_a_surface_stay_on_it():
    table = SupportGeometry("table", np.eye(4), np.array([0.2, 0.1, 0.02]), False)
    rng = np.random.default_rng(1)
    for pose in placement_poses(np.eye(3), BoxGeometry(np.full(3, 0.02)), table, rng, count=30):
        assert abs(pose[0, 3]) <= 0.2 - 0.02 and abs(pose[1, 3]) <= 0.1 - 0.02
        assert pose[2, 3] == pytest.approx(0.02 + 0.02 + 0.003)


def _blocked_world(stack_env):
    """cube_0 in the middle of the workspace, cube_1 out of the way."""
    world = stack_env.collision_world()
    world.set_object_pose("cube_0", np.array([0.5, 0.0, 0.825]), np.array([1.0, 0, 0, 0]))
    world.set_object_pose("cube_1", np.array([0.3, 0.5, 0.82]), np.array([1.0, 0, 0, 0]))
    return world


def _blocked_motion(scene, stack_env):
    """Start and goal on either side of cube_0, with the TCP low over the table."""
    kinematics = scene.kinematics
    home = stack_env.oracle().robot.q
    confs = []
    for dy in (-0.1, 0.1):  # mostly a turn of joint 1, sweeping through the block
        target = kinematics.fk(home)
        target[:3, 3] = [0.5, dy, 0.835]
        confs.append(kinematics.ik(target, home))
    return confs


def test_rrt_paths_are_collision_free_on_a_dense_recheck(scene, stack_env):
    start, goal = _blocked_motion(scene, stack_env)
    world = _blocked_world(stack_env)
    checker = CollisionChecker(world)
    assert checker.valid(start) and checker.valid(goal)
    assert not checker.segment_valid(start, goal)  # the straight line hits the block
    # Only the check budget may end the search, so the seed alone decides the path even
    # on a loaded machine (the wall-clock cap is a safety net, not part of the contract).
    config = MotionConfig(time_cap_s=30.0)
    result = plan_motion(checker, start, goal, scene.lower, scene.upper, seed=3, config=config)
    assert result.path is not None, result.reason
    np.testing.assert_allclose(result.path[0], start)
    np.testing.assert_allclose(result.path[-1], goal)
    # Independent, finer re-check than the planner's own.
    assert CollisionChecker(world).path_valid(result.path, resolution=0.0005)
    again = plan_motion(
        CollisionChecker(world), start, goal, scene.lower, scene.upper, seed=3, config=config
    )
    assert all(np.array_equal(a, b) for a, b in zip(result.path, again.path, strict=True))


def test_a_past_deadline_stops_the_motion_search(scene, stack_env):
    start, goal = _blocked_motion(scene, stack_env)
    checker = CollisionChecker(_blocked_world(stack_env))
    config = MotionConfig(time_cap_s=30.0)
    result = plan_motion(
        checker, start, goal, scene.lower, scene.upper, 3, config, deadline=time.perf_counter()
    )
    # The same query finds a path without the deadline (the test above), so only the
    # deadline can have stopped this one.
    assert result.path is None and "cap" in result.reason
    assert result.checks < config.max_checks // 10


def test_motion_to_a_colliding_goal_fails_with_a_reason(scene, stack_env):
    kinematics = scene.kinematics
    home = stack_env.oracle().robot.q
    target = kinematics.fk(home)
    target[:3, 3] = [0.6, 0.0, 0.75]  # TCP under the table top
    goal = kinematics.ik(target, home)
    checker = CollisionChecker(stack_env.collision_world())
    result = plan_motion(checker, home, goal, scene.lower, scene.upper, seed=0)
    assert result.path is None and "goal" in result.reason


def test_retimed_trajectories_respect_limits_and_stay_collision_free(scene, stack_env):
    start, goal = _blocked_motion(scene, stack_env)
    checker = CollisionChecker(_blocked_world(stack_env))
    # The check budget, not the wall-clock cap, must end the search on a loaded machine.
    config = MotionConfig(time_cap_s=30.0)
    path = plan_motion(checker, start, goal, scene.lower, scene.upper, 3, config).path
    rng = np.random.default_rng(0)
    trajectory = smooth_and_retime(path, checker, scene.velocity_limits, 0.05, rng)
    assert trajectory is not None
    np.testing.assert_allclose(trajectory.positions[0], start, atol=1e-6)
    np.testing.assert_allclose(trajectory.positions[-1], goal, atol=1e-6)
    velocity = np.abs(np.diff(trajectory.positions, axis=0)) / trajectory.dt
    assert np.all(velocity <= scene.velocity_limits * 0.5 * 1.05)
    assert checker.path_valid(list(trajectory.positions), resolution=0.0005)
    plain = retime([start, goal], scene.velocity_limits, 0.05)
    assert plain.duration > 0 and len(plain.positions) >= 3
