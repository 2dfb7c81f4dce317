"""Building a library object: its convex decomposition and its validated grasp set.

The grasp set is sampled (antipodal candidates) or imported (ACRONYM's), re-validated in
MuJoCo with the env's gripper, and written in ACRONYM's HDF5 layout under the Optimus
cache, keyed by the mesh hash and the settings that produced it, so a rebuild happens only
when the mesh, CoACD's settings or the validation protocol change. ``optimus-objects
build`` runs this for the whole library ahead of time, in parallel;
:mod:`optimus_envs.objects.library` runs it on first use.

Each object has two grasp sets, each its own file with its own key: the table-top set
(:class:`GraspBuildSettings` defaults: approaches from any side, mostly from above) and the
shelf set (:data:`SHELF_GRASP_SETTINGS`: horizontal approaches validated inside a shelf,
named ``<object>-<mesh hash>-shelf-<key>.h5``).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from optimus_envs.assets.cache import cache_root
from optimus_envs.objects.acronym import GraspSet, read_acronym_h5, write_acronym_h5
from optimus_envs.objects.asset import ObjectAsset
from optimus_envs.objects.decomposition import (
    ConvexDecomposition,
    DecompositionSettings,
    decompose,
    is_cached,
)
from optimus_envs.objects.grasp_sampling import (
    AntipodalSettings,
    HorizontalApproach,
    sample_antipodal_grasps,
)
from optimus_envs.objects.grasp_validation import (
    GraspValidator,
    ShelfValidation,
    ValidationSettings,
)
from optimus_envs.robot.panda import GRIPPER_SQUEEZE_SETPOINT, PandaGains

# 2: the table in the reachability check; 3: the object stands on the table while closing.
# (The shelf options and the approaches written into the files did not change version 3's
# table-top sets, whose keys and contents stay as they were.)
GRASP_FILE_VERSION = 3
# A sampling round can give no candidate at all (a shelf set of an object lower than the
# hand is thick); after this many such rounds in a row the build stops with what it has.
# Table-top sets never see one, so their candidate streams are unchanged.
MAX_EMPTY_ROUNDS = 20


def _without_unset(value: object) -> object:
    """``asdict``'s payload with None-valued fields dropped, at any depth.

    Optional protocol extensions (``AntipodalSettings.horizontal``,
    ``ValidationSettings.shelf``) default to None; dropping them while unset keeps the keys of
    every set built before they existed.
    """
    if isinstance(value, dict):
        return {k: _without_unset(v) for k, v in value.items() if v is not None}
    return value


@dataclass(frozen=True)
class GraspBuildSettings:
    """How many grasps to find and how hard to look; part of the grasp cache key."""

    target_successes: int = 64
    batch_points: int = 150  # surface samples per round of candidates
    max_candidates: int = 6000
    seed: int = 0
    antipodal: AntipodalSettings = field(default_factory=AntipodalSettings)
    validation: ValidationSettings = field(default_factory=ValidationSettings)

    def key(self) -> str:
        # The gripper's physics is part of what a validation result means.
        payload = {
            **_without_unset(asdict(self)),
            "gains": asdict(PandaGains()),
            "squeeze": GRIPPER_SQUEEZE_SETPOINT,
            "version": GRASP_FILE_VERSION,
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:8]

    @property
    def is_shelf(self) -> bool:
        return self.antipodal.horizontal is not None or self.validation.shelf is not None


SHELF_GRASP_SETTINGS = GraspBuildSettings(
    target_successes=32,
    max_candidates=1500,
    antipodal=AntipodalSettings(horizontal=HorizontalApproach()),
    validation=ValidationSettings(shelf=ShelfValidation()),
)
"""Shelf grasps: horizontal approaches (:class:`HorizontalApproach`), validated under the
board above (:class:`ShelfValidation`), 32 per object, out of at most 1500 candidates: in the
survey of the catalog an object that reached no 32 stopped there after 2 to 50 s, and one
that did needed 59 to 1267 candidates."""


@dataclass(frozen=True)
class ObjectBuildReport:
    """What building one object took and gave (for the build summary)."""

    name: str
    category: str
    parts: int
    candidates: int
    validated: int
    seconds: float
    cached: bool
    grasp_seconds: float = 0.0  # of ``seconds``, finding (or loading) the grasp set


def library_dir() -> Path:
    path = cache_root() / "objects"
    (path / "grasps").mkdir(parents=True, exist_ok=True)
    (path / "meshes").mkdir(parents=True, exist_ok=True)
    return path


def _mesh_reference(asset: ObjectAsset) -> str:
    """The mesh path stored in the grasp file, relative to the library dir (as ACRONYM)."""
    return f"meshes/{asset.category}/{asset.name}-{asset.mesh_hash}.obj"


def _grasp_path(asset: ObjectAsset, settings: GraspBuildSettings) -> Path:
    key = f"shelf-{settings.key()}" if settings.is_shelf else settings.key()
    return library_dir() / "grasps" / f"{asset.name}-{asset.mesh_hash}-{key}.h5"


def generate_grasps(
    asset: ObjectAsset, decomposition: ConvexDecomposition, settings: GraspBuildSettings
) -> GraspSet:
    """Sample antipodal candidates and validate them until enough hold (or the budget ends).

    Deterministic: the candidate stream depends only on ``settings.seed`` and the mesh.
    """
    rng = np.random.default_rng([settings.seed, int(asset.mesh_hash, 16) % 2**32])
    validator = GraspValidator(asset, decomposition, settings.validation)
    transforms, success, widths = [], [], []
    empty_rounds = 0
    kind = "shelf grasps" if settings.is_shelf else "grasps"
    # A first use builds this (seconds per object) before an env can act: say so.
    progress = tqdm(
        total=settings.target_successes,
        desc=f"Optimus: validating {asset.name}'s {kind} once (cached)",
        unit="grasp",
        leave=False,
        disable=None,  # only on a terminal
    )
    while sum(success) < settings.target_successes and len(success) < settings.max_candidates:
        candidates = sample_antipodal_grasps(
            asset.mesh, settings.batch_points, rng, settings.antipodal
        )
        if len(candidates) == 0:
            empty_rounds += 1
            if empty_rounds >= MAX_EMPTY_ROUNDS:
                break
            continue
        empty_rounds = 0
        order = rng.permutation(len(candidates))
        room = settings.max_candidates - len(success)
        for index in order[:room]:
            held, width, _reason = validator.test(candidates.transforms[index])
            transforms.append(candidates.transforms[index])
            success.append(1.0 if held else 0.0)
            widths.append(width)
            progress.update(int(held))
            if sum(success) >= settings.target_successes:
                break
    progress.close()
    mode = settings.antipodal.approach_mode
    if not transforms:
        return GraspSet(np.zeros((0, 4, 4)), np.zeros(0), np.zeros(0), mode)
    return GraspSet(np.array(transforms), np.array(success), np.array(widths), mode)


def revalidate_grasps(
    asset: ObjectAsset,
    decomposition: ConvexDecomposition,
    source: GraspSet,
    settings: GraspBuildSettings,
) -> GraspSet:
    """Re-test a dataset's successful grasps (ACRONYM's) with our gripper and physics."""
    validator = GraspValidator(asset, decomposition, settings.validation)
    chosen = source.successful()
    if len(chosen) > settings.max_candidates:
        rng = np.random.default_rng(settings.seed)
        keep = np.sort(rng.choice(len(chosen), settings.max_candidates, replace=False))
        chosen = GraspSet(chosen.transforms[keep], chosen.success[keep])
    results = [validator.test(t) for t in chosen.transforms]
    return GraspSet(
        chosen.transforms,
        np.array([1.0 if held else 0.0 for held, _, _ in results]),
        np.array([width for _, width, _ in results]),
    )


def _write_mesh(asset: ObjectAsset) -> None:
    path = library_dir() / _mesh_reference(asset)
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        asset.mesh.export(tmp, file_type="obj")
        tmp.replace(path)


def build_grasps(
    asset: ObjectAsset,
    decomposition: ConvexDecomposition,
    settings: GraspBuildSettings | None = None,
    source_grasps: GraspSet | None = None,
) -> tuple[GraspSet, Path, bool]:
    """The object's grasp set from its ACRONYM-layout file, generating the file if missing.

    ``source_grasps`` (an imported ACRONYM set) are re-validated instead of sampling new
    ones. Returns the set, the file and whether it came from the cache.
    """
    settings = settings or GraspBuildSettings()
    path = _grasp_path(asset, settings)
    if path.exists():
        grasps, _info = read_acronym_h5(path)
        return grasps, path, True
    if source_grasps is None:
        grasps = generate_grasps(asset, decomposition, settings)
    else:
        grasps = revalidate_grasps(asset, decomposition, source_grasps, settings)
    _write_mesh(asset)
    # A temporary name and a rename: an interrupted build leaves no truncated file.
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    write_acronym_h5(
        tmp,
        grasps,
        mesh_file=_mesh_reference(asset),
        scale=1.0,
        mass=asset.mass,
        friction=asset.material.friction,
        density=asset.material.density,
    )
    tmp.replace(path)
    return grasps, path, False


def build_object(
    asset: ObjectAsset,
    decomposition_settings: DecompositionSettings | None = None,
    grasp_settings: GraspBuildSettings | None = None,
    source_grasps: GraspSet | None = None,
) -> ObjectBuildReport:
    """Decompose and grasp ``asset`` (or load both from the cache), for ahead-of-time builds."""
    start = time.perf_counter()
    decomposition_cached = is_cached(asset.mesh, decomposition_settings)
    decomposition = decompose(asset.mesh, decomposition_settings)
    grasp_start = time.perf_counter()
    grasps, _path, grasps_cached = build_grasps(asset, decomposition, grasp_settings, source_grasps)
    grasp_seconds = time.perf_counter() - grasp_start
    return ObjectBuildReport(
        name=asset.name,
        category=asset.category,
        parts=len(decomposition.parts),
        candidates=len(grasps),
        validated=len(grasps.successful()),
        seconds=time.perf_counter() - start,
        cached=decomposition_cached and grasps_cached,
        grasp_seconds=grasp_seconds,
    )
