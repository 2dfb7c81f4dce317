"""The object library's collision models and grasp sets, checked in MuJoCo."""

from __future__ import annotations

import h5py
import mujoco
import numpy as np
import pytest
import trimesh

from optimus_envs.objects import decomposition as decomposition_module
from optimus_envs.objects.acronym import ACRONYM_REQUIRED_KEYS, read_acronym_h5
from optimus_envs.objects.catalog import catalog_object
from optimus_envs.objects.decomposition import decompose, is_cached
from optimus_envs.objects.grasp_sampling import (
    FINGERTIP_BEYOND_TCP,
    PAD_HALF_WIDTH,
    AntipodalSettings,
    sample_antipodal_grasps,
)
from optimus_envs.objects.grasp_validation import GraspValidator
from optimus_envs.objects.library import (
    GraspBuildSettings,
    build_grasps,
    generate_grasps,
    load_grasps,
    load_object,
    object_set,
)
from optimus_envs.robot import panda
from optimus_envs.scene.builder import add_fixed_box, add_mesh_object
from optimus_envs.scene.layout import TABLE

SETTLE_SECONDS = 1.0


def _dropped_on_table(name: str) -> tuple[mujoco.MjModel, mujoco.MjData, int]:
    obj = load_object(name)
    spec = mujoco.MjSpec()
    panda.configure_physics(spec)
    add_fixed_box(spec, TABLE)
    add_mesh_object(spec, "object", obj.asset, obj.decomposition, obj.asset.material.rgba)
    model = spec.compile()
    data = mujoco.MjData(model)
    body = model.body("object").id
    address = model.jnt_qposadr[model.body_jntadr[body]]
    data.qpos[address : address + 3] = [0.6, 0.0, TABLE.top_z + 0.002]
    data.qpos[address + 3 : address + 7] = [np.cos(0.3), 0.0, 0.0, np.sin(0.3)]
    return model, data, body


@pytest.mark.parametrize("name", object_set("72"))
def test_every_object_settles_on_a_table(name: str) -> None:
    """Dropped 2 mm above the table, each object comes to rest upright where it landed:
    no explosion, no tunnelling through the table, no jitter once settled."""
    model, data, body = _dropped_on_table(name)
    steps = round(SETTLE_SECONDS / model.opt.timestep)
    start = data.qpos[:3].copy()
    late_positions = []
    for step in range(steps):
        mujoco.mj_step(model, data)
        assert np.all(np.isfinite(data.qpos)), f"{name} exploded"
        if step >= steps - 100:
            late_positions.append(data.xpos[body].copy())
    late = np.array(late_positions)
    assert np.linalg.norm(data.qvel[:3]) < 0.01, f"{name} is still moving"
    assert np.ptp(late, axis=0).max() < 5e-4, f"{name} jitters"
    assert data.xpos[body][2] > TABLE.top_z - 0.003, f"{name} sank into the table"
    assert np.linalg.norm(data.xpos[body][:2] - start[:2]) < 0.02, f"{name} slid or bounced"
    upright = data.xmat[body].reshape(3, 3)[2, 2]
    assert upright > np.cos(np.deg2rad(5)), f"{name} toppled"
    penetration = -min(0.0, *(data.contact.dist[: data.ncon]))
    assert penetration < 2e-3, f"{name} penetrates the table by {penetration * 1000:.1f} mm"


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
