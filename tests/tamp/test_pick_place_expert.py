"""The TAMP expert solves the household-object tasks from their goal facts alone."""

import gymnasium as gym
import numpy as np
import pytest

from optimus_envs.world_state import MeshGeometry
from optimus_tamp.execution.expert import TampExpert
from optimus_tamp.geometry.grasps import object_grasps
from optimus_tamp.geometry.placements import (
    DEFAULT_CLEARANCE,
    SupportGeometry,
    placement_poses,
    stable_rotations,
)
from optimus_tamp.planner.results import SegmentKind
from tests.tamp.test_expert import _run


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_expert_solves_pick_place_1(seed):
    env = TampExpert(gym.make("Optimus/PickPlace-1-v0", obs_type="state"))
    info, kinds = _run(env, seed)
    assert info["is_success"]
    assert kinds.count(SegmentKind.GRASP) >= 5 and SegmentKind.RELEASE in kinds
    assert info["expert"]["skeleton"][1].startswith("(pick object")
    position = env.unwrapped.environment_state()[:3]
    assert position[1] < 0  # on the right platform
    env.close()


@pytest.fixture(scope="module")
def mug_world():
    env = gym.make("Optimus/PickPlace-1-v0", obs_type="state")
    env.reset(seed=0)
    world = env.unwrapped.oracle()
    env.close()
    return world


def test_the_grasp_stream_draws_from_the_object_grasp_set(mug_world):
    geometry = mug_world.object("object").geometry
    assert isinstance(geometry, MeshGeometry)
    grasps = object_grasps(geometry)
    assert len(grasps) == len(geometry.grasps) >= 50
    np.testing.assert_array_equal(grasps[3].tcp_in_object, geometry.grasps[3])


def test_mesh_placements_rest_on_the_support_in_stable_poses(mug_world):
    geometry = mug_world.object("object").geometry
    platform = mug_world.surface("platform_right")
    support = SupportGeometry(
        platform.name, platform.pose.matrix(), np.asarray(platform.half_extents), False
    )
    others = stable_rotations(geometry)
    assert others and np.allclose(others[0] @ others[0].T, np.eye(3), atol=1e-9)
    rng = np.random.default_rng(0)
    poses = list(
        placement_poses(np.eye(3), geometry, support, rng, 8, other_stable_rotations=others)
    )
    assert len(poses) == 8
    for pose in poses:
        lowest = (geometry.vertices @ pose[:3, :3].T + pose[:3, 3])[:, 2].min()
        assert lowest == pytest.approx(platform.top_z + DEFAULT_CLEARANCE, abs=1e-9)
        offset = np.abs(pose[:2, 3] - platform.pose.position[:2])
        assert np.all(offset <= platform.half_extents[:2])
    # The first half keep the carried (upright) orientation, turned about the vertical.
    assert all(pose[2, 2] == pytest.approx(1.0) for pose in poses[:4])


def test_one_expert_solves_episodes_with_different_objects():
    """PickPlace-19 switches MuJoCo models between episodes; the expert's planning scene
    must follow (a stale scene made every pick infeasible)."""
    env = TampExpert(gym.make("Optimus/PickPlace-19-v0", obs_type="state"))
    objects = set()
    for seed in (0, 1):
        info, _ = _run(env, seed)
        assert info["is_success"], seed
        objects.add(env.unwrapped.variant)
    assert len(objects) == 2
    env.close()
