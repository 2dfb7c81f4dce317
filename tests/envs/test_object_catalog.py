"""The procedural object catalog: reproducible, well-formed, in the object frame, graspable."""

from __future__ import annotations

import subprocess
import sys
import time
from collections import Counter

import numpy as np
import pytest
import trimesh

from optimus_envs.objects.catalog import (
    CATALOG_SEED,
    MASS_RANGE_KG,
    OBJECT_SETS,
    TASK_OBJECTS,
    _build_catalog,
    build_catalog,
    catalog_object,
)

REQUIRED_CATEGORIES = {
    "mug", "cup", "bowl", "bottle", "can", "box", "cereal_box", "milk_carton", "bread", "vase",
    "basket", "jar", "pitcher", "magnet",
}  # fmt: skip
CAVITY_CATEGORIES = {"mug", "cup", "bowl", "vase", "pitcher", "basket", "cooking_pot"}
ALL_NAMES = OBJECT_SETS["72"]

GRIPPER_SPAN = 0.075  # widest graspable chord: the Panda opens to 8 cm, less a little margin
FINGER_CLEARANCE = 0.015  # free space a finger needs beside the grasped part (rim, handle bar)
MIN_WALL = 0.004
FRICTION_CONE_DEG = 20.0  # surface normals this close to the closing direction do not slip


def _hashes(seed: int) -> dict[str, str]:
    return {asset.name: asset.mesh_hash for asset in build_catalog(seed)}


# ---------------------------------------------------------------------------------------------
# Reproducibility and bookkeeping
# ---------------------------------------------------------------------------------------------


def test_same_seed_gives_identical_meshes():
    rebuilt = _build_catalog.__wrapped__(CATALOG_SEED)  # bypass the cache: really regenerate
    assert {asset.name: asset.mesh_hash for asset in rebuilt} == _hashes(CATALOG_SEED)


def test_same_seed_gives_identical_meshes_in_a_fresh_process():
    script = (
        "from optimus_envs.objects.catalog import build_catalog\n"
        "for a in build_catalog(0): print(a.name, a.mesh_hash)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=120
    )
    fresh = dict(line.split() for line in result.stdout.splitlines())
    assert fresh == _hashes(0)


def test_a_different_seed_changes_every_mesh():
    seed0, seed1 = _hashes(0), _hashes(1)
    assert seed0.keys() == seed1.keys()
    assert all(seed0[name] != seed1[name] for name in seed0)


def test_catalog_has_72_distinct_objects_across_all_categories():
    catalog = build_catalog()
    names = [asset.name for asset in catalog]
    assert len(catalog) == 72
    assert names == sorted(names) and tuple(names) == ALL_NAMES
    assert len(set(names)) == 72
    assert len({asset.mesh_hash for asset in catalog}) == 72
    counts = Counter(asset.category for asset in catalog)
    assert len(counts) >= 14 and counts.keys() >= REQUIRED_CATEGORIES
    assert max(counts.values()) - min(counts.values()) <= 1  # roughly even
    assert all(asset.name.startswith(asset.category + "_") for asset in catalog)


def test_catalog_builds_quickly():
    start = time.perf_counter()
    _build_catalog.__wrapped__(12345)
    assert time.perf_counter() - start < 5.0


def test_object_sets_are_nested_and_the_19_set_spans_every_category():
    one, nineteen, everything = (set(OBJECT_SETS[key]) for key in ("1", "19", "72"))
    assert (len(one), len(nineteen), len(everything)) == (1, 19, 72)
    assert one < nineteen < everything
    assert everything == set(ALL_NAMES)
    assert catalog_object(next(iter(one))).category == "mug"
    categories = {asset.category for asset in build_catalog()}
    assert {catalog_object(name).category for name in nineteen} == categories


def test_task_objects_name_catalog_objects_of_their_role():
    expected_category = {"soda_can": "can"}
    for role, name in TASK_OBJECTS.items():
        assert catalog_object(name).category == expected_category.get(role, role)
    assert set(TASK_OBJECTS.values()) <= set(OBJECT_SETS["19"])


def test_unknown_name_raises_key_error_listing_valid_names():
    with pytest.raises(KeyError, match=r"'teapot_00'.*mug_00"):
        catalog_object("teapot_00")


def test_catalog_object_returns_the_cached_asset():
    assert catalog_object("mug_00") is next(a for a in build_catalog() if a.name == "mug_00")


# ---------------------------------------------------------------------------------------------
# Per-object geometry and physics
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ALL_NAMES)
def test_mesh_is_watertight_sized_and_in_the_object_frame(name: str):
    asset = catalog_object(name)
    mesh = asset.mesh
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume > 0
    assert len(mesh.split(only_watertight=False)) == 1  # one body: no floating handle
    assert len(mesh.faces) <= 4000
    lower, upper = mesh.bounds
    assert abs(lower[2]) < 1e-6
    np.testing.assert_allclose((lower[:2] + upper[:2]) / 2, 0.0, atol=1e-6)
    height = upper[2] - lower[2]
    min_height = 0.01 if asset.category == "magnet" else 0.02  # fridge magnets lie flat
    assert min_height <= height <= 0.22
    assert MASS_RANGE_KG[0] <= asset.mass <= MASS_RANGE_KG[1]
    assert 0.4 <= asset.material.friction <= 1.0


# ---------------------------------------------------------------------------------------------
# Graspability: planar sections, probed with parallel chords
# ---------------------------------------------------------------------------------------------


def _section(mesh: trimesh.Trimesh, z: float) -> tuple[np.ndarray, np.ndarray]:
    """The horizontal section of ``mesh`` at height z.

    Returns its 2D line segments, shape (n, 2, 2), and the 3D unit normal of the face each
    segment was cut from, shape (n, 3).
    """
    segments, faces = trimesh.intersections.mesh_plane(
        mesh, [0.0, 0.0, 1.0], [0.0, 0.0, z], return_faces=True
    )
    return np.asarray(segments)[:, :, :2], mesh.face_normals[faces]


def _chord(
    section: tuple[np.ndarray, np.ndarray], angle: float, offset: float
) -> list[tuple[float, float, bool]]:
    """Where the line {p : p . n = offset}, n perpendicular to direction ``angle``, is inside.

    Returns the inside intervals (start, end, antipodal) along the direction, in order.
    ``antipodal`` says whether the surface normals at both ends lie within the friction cone
    of the (horizontal) closing direction, so the fingers would not squeeze out; it uses the
    3D normals, so the sloping top of a sphere does not count. Crossings are paired by the
    even-odd rule, valid because a watertight mesh's section is closed loops.
    """
    segments, normals = section
    direction = np.array([np.cos(angle), np.sin(angle)])
    normal = np.array([-direction[1], direction[0]])
    along, across = segments @ direction, segments @ normal  # (n, 2) each
    crosses = (across[:, 0] > offset) != (across[:, 1] > offset)
    if not crosses.any():
        return []
    a0, a1, c0, c1 = along[crosses, 0], along[crosses, 1], across[crosses, 0], across[crosses, 1]
    position = a0 + (offset - c0) * (a1 - a0) / (c1 - c0)
    alignment = np.abs(normals[crosses, :2] @ direction)  # cos(normal, closing direction)
    order = np.argsort(position)
    position, alignment = position[order], alignment[order]
    if len(position) % 2:
        return []  # the line grazed a vertex; a neighbouring offset will do
    grip = alignment >= np.cos(np.radians(FRICTION_CONE_DEG))
    return [
        (position[i], position[i + 1], bool(grip[i] and grip[i + 1]))
        for i in range(0, len(position), 2)
    ]


def _graspable_chord(mesh: trimesh.Trimesh) -> tuple[float, float, float, float] | None:
    """A horizontal pinch the Panda could make, as (z, angle, offset, width), or None.

    A pinch is an inside interval of a section chord that is at least a wall thick and at most
    the gripper span, is antipodal, and has room for a finger beyond each end: open space
    outside the object, or a cavity, or the gap between a handle and its body. This is a
    planar necessary condition (it ignores approach paths), which is what a catalog test can
    check cheaply; the grasp generator decides the rest.
    """
    height = mesh.extents[2]
    for fraction in (0.5, 0.25, 0.75, 0.9, 0.97, 0.1):
        z = fraction * height + 1.37e-5  # off any vertex ring
        section = _section(mesh, z)
        if not len(section[0]):
            continue
        for angle in np.radians(np.arange(0.0, 180.0, 15.0)):
            normal = np.array([-np.sin(angle), np.cos(angle)])
            across = section[0].reshape(-1, 2) @ normal
            for offset in np.arange(across.min(), across.max(), 0.0025) + 1.1e-4:
                intervals = _chord(section, angle, offset)
                for i, (start, end, antipodal) in enumerate(intervals):
                    before = start - intervals[i - 1][1] if i > 0 else np.inf
                    after = intervals[i + 1][0] - end if i + 1 < len(intervals) else np.inf
                    fits = MIN_WALL - 1e-4 <= end - start <= GRIPPER_SPAN
                    if fits and antipodal and min(before, after) >= FINGER_CLEARANCE:
                        return z, angle, offset, end - start
    return None


@pytest.mark.parametrize("name", ALL_NAMES)
def test_object_offers_a_pinch_grasp_within_the_gripper_span(name: str):
    assert _graspable_chord(catalog_object(name).mesh) is not None, name


@pytest.mark.parametrize(
    "name", [name for name in ALL_NAMES if name.rsplit("_", 1)[0] in CAVITY_CATEGORIES]
)
def test_cavity_walls_are_at_least_4mm_thick(name: str):
    # A chord along y through the axis meets only the walls: handles stick out along +x,
    # spouts along -x, and a basket's arch stands in the x-z plane above the rim (a basket is
    # probed lower, since its rim is at only about half its height).
    asset = catalog_object(name)
    fractions = (0.15, 0.35) if asset.category == "basket" else (0.3, 0.9)
    for fraction in fractions:
        z = fraction * asset.mesh.extents[2] + 1.37e-5
        intervals = _chord(_section(asset.mesh, z), np.pi / 2, 1.1e-4)
        assert len(intervals) == 2, (fraction, intervals)
        assert all(end - start >= MIN_WALL - 1e-4 for start, end, _ in intervals), intervals
        assert intervals[1][0] - intervals[0][1] >= FINGER_CLEARANCE  # room inside for a finger
