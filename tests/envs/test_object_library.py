"""The object library's collision models and grasp sets, checked in MuJoCo."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import trimesh

from optimus_envs.objects import decomposition as decomposition_module
from optimus_envs.objects.acronym import ACRONYM_REQUIRED_KEYS, read_acronym_h5
from optimus_envs.objects.build import GraspBuildSettings, build_grasps, generate_grasps
from optimus_envs.objects.catalog import catalog_object
from optimus_envs.objects.decomposition import decompose, is_cached
from optimus_envs.objects.grasp_sampling import (
    FINGERTIP_BEYOND_TCP,
    PAD_HALF_WIDTH,
    AntipodalSettings,
    sample_antipodal_grasps,
)
from optimus_envs.objects.grasp_validation import GraspValidator
from optimus_envs.objects.library import load_grasps, load_object, object_set
from optimus_envs.scene.settling import SettleResult, settle_on_table


@pytest.mark.parametrize("name", object_set("19"))
def test_every_object_settles_on_a_table(name: str) -> None:
    """Dropped 2 mm above the table, each object comes to rest upright where it landed:
    no explosion, no tunnelling through the table, no jitter once settled. The 19-object
    set spans every category; benchmarks/object_settling.py checks all 72, whose convex
    decompositions would add minutes to a first run of the suite."""
    assert settle_on_table(name).problems() == []


def test_the_drop_check_names_what_failed() -> None:
    rested = SettleResult("mug_00", True, 0.0, 1e-5, 0.0, 0.001, 0.5, 1e-4)
    assert rested.problems() == []
    toppled = SettleResult("vase_00", True, 0.2, 1e-5, -0.01, 0.001, 80.0, 1e-4)
    assert toppled.problems() == [
        "vase_00 is still moving at 0.200 m/s",
        "vase_00 sank into the table",
        "vase_00 toppled (80.0 deg)",
    ]
    nan = float("nan")
    assert SettleResult("bowl_00", False, *[nan] * 6).problems() == ["bowl_00 exploded"]


def test_decomposition_keeps_the_cavity_and_is_cached() -> None:
    mug = load_object(object_set("1")[0])
    assert mug.decomposition.used_coacd and len(mug.decomposition.parts) > 1
    mesh = mug.asset.mesh
    top = mesh.bounds[1, 2]
    inside_cup = np.array([[0.0, 0.0, 0.7 * top]])
    assert not any(hull.contains(inside_cup)[0] for hull in mug.decomposition.hulls())
    assert is_cached(mesh)
    again = decompose(mesh)
    assert all(
        np.array_equal(a, b) for a, b in zip(again.parts, mug.decomposition.parts, strict=True)
    )


def test_convex_objects_skip_coacd() -> None:
    can = catalog_object(next(n for n in object_set("72") if n.startswith("can")))
    decomposition = decompose(can.mesh)
    assert not decomposition.used_coacd and len(decomposition.parts) == 1


def test_a_corrupt_cached_decomposition_fails_loudly(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("OPTIMUS_CACHE_DIR", str(tmp_path))
    box = trimesh.creation.box((0.05, 0.05, 0.05))
    decompose(box)
    (cached,) = (tmp_path / "objects" / "coacd").glob("*.npz")
    cached.write_bytes(b"not an npz archive")
    with pytest.raises(ValueError, match="corrupt"):
        decomposition_module.decompose(box)


def test_grasp_files_match_the_acronym_schema() -> None:
    name = object_set("1")[0]
    obj = load_object(name)
    grasps, path, _cached = build_grasps(obj.asset, obj.decomposition)
    with h5py.File(path, "r") as f:
        for key in ACRONYM_REQUIRED_KEYS:
            assert key in f, key
        assert f["grasps/transforms"].shape == (len(grasps), 4, 4)
        assert f["grasps/qualities/flex/object_in_gripper"].shape == (len(grasps),)
        assert f["object/file"][()].decode().startswith("meshes/")
        assert float(f["object/scale"][()]) == 1.0
    read, info = read_acronym_h5(path)
    np.testing.assert_allclose(read.transforms, grasps.transforms, atol=1e-12)
    assert info.mass == pytest.approx(obj.asset.mass)
    assert len(grasps.successful()) >= 50
    assert read.approach_mode == "any"
    np.testing.assert_allclose(read.approaches, read.transforms[:, :3, 2], atol=1e-12)


def test_todays_grasp_sets_keep_their_cache_key() -> None:
    """The shelf options (None by default) stay out of the key, so every table-top set built
    before them is still found in the cache and every task keeps its grasps. Change this
    only together with GRASP_FILE_VERSION, when the table-top protocol itself changes."""
    settings = GraspBuildSettings()
    assert settings.antipodal.horizontal is None and settings.validation.shelf is None
    assert settings.key() == "3ddc1c68"
    assert not settings.is_shelf


def test_grasps_from_the_file_hold_in_simulation() -> None:
    name = object_set("1")[0]
    obj = load_object(name)
    grasps = load_grasps(name)
    validator = GraspValidator(obj.asset, obj.decomposition)
    held = grasps.successful().transforms[:6]
    failed = grasps.transforms[grasps.success < 0.5][:6]
    assert all(validator.test(t)[0] for t in held)
    assert not any(validator.test(t)[0] for t in failed)


def test_grasp_generation_is_deterministic() -> None:
    obj = load_object(object_set("1")[0])
    settings = GraspBuildSettings(target_successes=3, max_candidates=60)
    first = generate_grasps(obj.asset, obj.decomposition, settings)
    second = generate_grasps(obj.asset, obj.decomposition, settings)
    np.testing.assert_array_equal(first.transforms, second.transforms)
    np.testing.assert_array_equal(first.success, second.success)


def test_grasps_from_above_keep_the_fingertips_off_the_table() -> None:
    magnet = catalog_object(next(n for n in object_set("72") if n.startswith("magnet")))
    candidates = sample_antipodal_grasps(magnet.mesh, 300, np.random.default_rng(0))
    from_above = candidates.transforms[candidates.transforms[:, 2, 2] < -0.5]
    assert len(from_above) > 10
    for pose in from_above:
        tip = pose[2, 3] + pose[2, 2] * FINGERTIP_BEYOND_TCP - abs(pose[2, 0]) * PAD_HALF_WIDTH
        assert tip >= AntipodalSettings().table_clearance - 1e-9
        assert tip < magnet.mesh.bounds[1, 2] - 0.003  # the pads still cover the magnet
