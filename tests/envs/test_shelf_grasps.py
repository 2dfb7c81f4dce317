"""Shelf grasps: horizontal approaches, validated in MuJoCo under the board above.

A top-down grasp cannot enter a shelf's 0.28 m gap, so the library keeps a second grasp set
per object: sideways closing, level or slightly downward approaches, and a validation that
lifts the object off its board, withdraws out of the shelf and only then lifts and shakes.
The full survey of the 72 catalog objects is ``benchmarks/object_library.py --shelf``; these
tests build one or two objects (seconds each) and read the rest from the cache.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from optimus_envs.objects.acronym import APPROACH_MODE_ATTR, APPROACHES_KEY
from optimus_envs.objects.build import SHELF_GRASP_SETTINGS, GraspBuildSettings, build_grasps
from optimus_envs.objects.catalog import (
    OBJECT_SETS,
    SHELF_MIN_GRASPS,
    SHELF_OBJECT_SETS,
    catalog_object,
)
from optimus_envs.objects.grasp_sampling import (
    AntipodalSettings,
    HorizontalApproach,
    fits_between_boards,
    sample_antipodal_grasps,
)
from optimus_envs.objects.grasp_validation import GraspValidator
from optimus_envs.objects.gripper_model import (
    HAND_HALF_THICKNESS,
    WRIST_HALF_THICKNESS,
    open_hand_points,
)
from optimus_envs.objects.library import load_object, load_shelf_grasps
from optimus_envs.objects.shelf import SHELF_CLEARANCE

CAN = "can_00"  # convex (one hull), 65 mm across, 135 mm tall: quick to validate
MODE = SHELF_GRASP_SETTINGS.antipodal.horizontal
SHELF = SHELF_GRASP_SETTINGS.validation.shelf


def _tcp(position, closing, approach) -> np.ndarray:
    """A TCP pose in our convention: +z approach, fingers closing along +-y."""
    closing, approach = np.asarray(closing, float), np.asarray(approach, float)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(closing, approach), closing, approach])
    pose[:3, 3] = position
    return pose


def _side_grasp(height: float, tilt_deg: float = 0.0) -> np.ndarray:
    """Across the can's axis at ``height``, approaching along +x, tilted down by ``tilt_deg``."""
    tilt = np.deg2rad(tilt_deg)
    return _tcp([0.0, 0.0, height], [0.0, 1.0, 0.0], [np.cos(tilt), 0.0, -np.sin(tilt)])


def test_the_documented_hand_thicknesses_match_its_collision_geometry() -> None:
    hand, with_wrist = open_hand_points(with_wrist=False), open_hand_points(with_wrist=True)
    assert np.abs(hand[:, 0]).max() == pytest.approx(HAND_HALF_THICKNESS, abs=5e-4)
    assert np.abs(with_wrist[:, 0]).max() == pytest.approx(WRIST_HALF_THICKNESS, abs=5e-4)
    assert WRIST_HALF_THICKNESS > HAND_HALF_THICKNESS  # the wrist sets the height bound
    assert with_wrist[:, 2].max() < 0.0095 + 1e-4  # nothing reaches past the fingertips


def test_shelf_sampling_yields_only_horizontal_approaches() -> None:
    can = catalog_object(CAN)
    settings = AntipodalSettings(horizontal=MODE)
    candidates = sample_antipodal_grasps(can.mesh, 200, np.random.default_rng(3), settings)
    assert len(candidates) > 50
    approach, closing = candidates.transforms[:, :3, 2], candidates.transforms[:, :3, 1]
    # Level to MODE.max_tilt_deg below horizontal, never above it.
    assert np.all(approach[:, 2] <= 1e-12)
    assert np.all(approach[:, 2] >= -np.sin(np.deg2rad(MODE.max_tilt_deg)) - 1e-12)
    # Fingers close sideways, never one under the object.
    assert np.all(np.abs(closing[:, 2]) <= np.sin(np.deg2rad(MODE.max_closing_tilt_deg)) + 1e-12)
    np.testing.assert_allclose(np.einsum("ni,ni->n", approach, closing), 0.0, atol=1e-9)
    # The open hand and wrist fit between the support (z = 0) and the board above.
    assert all(fits_between_boards(pose, MODE) for pose in candidates.transforms)
    assert candidates.transforms[:, 2, 3].min() >= MODE.support_clearance
    # The default mode on the same mesh does come from above.
    table = sample_antipodal_grasps(can.mesh, 200, np.random.default_rng(3))
    assert np.any(table.transforms[:, 2, 2] < -0.9)


def test_the_height_bound_comes_from_the_hand_and_the_wrist() -> None:
    # Level, the wrist's half-thickness plus the clearance is the lowest TCP height.
    lowest = WRIST_HALF_THICKNESS + MODE.support_clearance
    assert fits_between_boards(_side_grasp(lowest + 1e-3), MODE)
    assert not fits_between_boards(_side_grasp(lowest - 1e-3), MODE)
    # Tilted down, the wrist behind the TCP rises, so the hand may go lower.
    assert fits_between_boards(_side_grasp(lowest - 0.02, tilt_deg=15.0), MODE)
    # The top of the wrist must stay the in-shelf lift and a centimetre under the board.
    highest = SHELF_CLEARANCE - MODE.ceiling_margin - WRIST_HALF_THICKNESS
    assert fits_between_boards(_side_grasp(highest - 1e-3), MODE)
    assert not fits_between_boards(_side_grasp(highest + 1e-3), MODE)
    assert not fits_between_boards(_side_grasp(0.05), HorizontalApproach(support_clearance=0.02))


def test_the_shelf_validator_takes_a_side_grasp_and_refuses_top_down_and_low_ones() -> None:
    can = load_object(CAN)
    shelf = GraspValidator(can.asset, can.decomposition, SHELF_GRASP_SETTINGS.validation)
    table = GraspValidator(can.asset, can.decomposition)
    # Across the middle of the can, level: held through lift, withdrawal and shake.
    held, width, reason = shelf.test(_side_grasp(0.07))
    assert (held, reason) == (True, "")
    assert width == pytest.approx(2 * 0.0325, abs=2e-3)
    # From above: fine on a table, but backing out along its approach hits the board above.
    top = can.asset.mesh.bounds[1, 2]
    top_down = _tcp([0.0, 0.0, top - 0.02], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0])
    assert table.test(top_down)[0]
    assert shelf.test(top_down) == (False, 0.0, "approach blocked")
    # Too low: the palm goes through the support.
    assert shelf.test(_side_grasp(0.02))[2] == "collision"
    # Low enough for the palm (31.6 mm) but not for the wrist behind it (43.9 mm): a table
    # grasp, not a shelf one.
    assert table.test(_side_grasp(0.04))[0]
    assert shelf.test(_side_grasp(0.04))[2] == "collision"


def test_a_shelf_set_is_its_own_file_and_records_its_approaches() -> None:
    assert GraspBuildSettings().key() != SHELF_GRASP_SETTINGS.key()
    can = load_object(CAN)
    grasps, path, _cached = build_grasps(can.asset, can.decomposition, SHELF_GRASP_SETTINGS)
    assert f"-shelf-{SHELF_GRASP_SETTINGS.key()}" in path.name
    assert grasps.approach_mode == "horizontal"
    with h5py.File(path, "r") as f:
        assert f.attrs[APPROACH_MODE_ATTR] == "horizontal"
        np.testing.assert_allclose(f[APPROACHES_KEY][()], grasps.approaches, atol=1e-12)
    assert len(grasps.successful()) == SHELF_GRASP_SETTINGS.target_successes
    assert can.shelf_grasps is load_shelf_grasps(CAN)  # cached, like grasps
    # Held grasps from the file hold again; failed ones fail again.
    validator = GraspValidator(can.asset, can.decomposition, SHELF_GRASP_SETTINGS.validation)
    assert all(validator.test(t)[0] for t in grasps.successful().transforms[:4])
    assert not any(validator.test(t)[0] for t in grasps.transforms[grasps.success < 0.5][:4])


def test_an_object_too_low_for_the_hand_has_an_empty_shelf_set() -> None:
    """A 12 mm magnet is thinner than the hand: no candidate at all, and no error."""
    magnet = load_object("magnet_00")
    assert len(magnet.validated_shelf_grasps) == 0
    assert magnet.shelf_grasps.approach_mode == "horizontal"
    assert len(magnet.validated_grasps) > 0  # from above, on a table, it is graspable


def test_the_shelf_sets_are_nested_and_span_the_categories_that_have_shelf_grasps() -> None:
    one, nineteen, every = (set(SHELF_OBJECT_SETS[k]) for k in ("1", "19", "72"))
    assert one < nineteen < every <= set(OBJECT_SETS["72"])
    assert len(nineteen) == 19
    categories = {name.rsplit("_", 1)[0] for name in every}
    assert categories == {name.rsplit("_", 1)[0] for name in nineteen}
    assert not categories & {"bowl", "cooking_pot", "magnet"}


@pytest.mark.parametrize("name", SHELF_OBJECT_SETS["19"])
def test_every_shelf_task_object_has_shelf_grasps_that_clear_the_board_above(name: str) -> None:
    """Read from the cache after ``benchmarks/object_library.py --shelf`` (or built here, up
    to about a minute per object on a cold cache). Geometric check, independent of the
    sampler's: the open hand and wrist at the grasp, 5 and 10 cm back along the approach and
    after the 3 cm lift stay above the support and below the board above."""
    held = load_shelf_grasps(name).successful()
    assert len(held) >= SHELF_MIN_GRASPS  # so, non-empty: what a Shelf task relies on
    points = open_hand_points(with_wrist=True)
    for pose in held.transforms:
        approach = pose[:3, 2]
        heights = points @ pose[2, :3] + pose[2, 3]
        for back in SHELF_GRASP_SETTINGS.validation.approach_offsets:
            raised = heights - approach[2] * back
            assert raised.max() < SHELF_CLEARANCE
        assert heights.min() > 0.0
        assert heights.max() + SHELF.lift_height < SHELF_CLEARANCE
        assert approach[2] <= 1e-9  # never from above
