"""Convex decomposition of object meshes with CoACD, cached on disk by mesh hash.

MuJoCo collides a mesh geom as its convex hull, so a mug simulated from its visual mesh
would have no cavity. CoACD (collision-aware approximate convex decomposition) splits it
into convex parts that keep the cavity: a finger fits inside the rim and things can be put
into a bowl. Decomposing takes seconds per object, so results are stored under the Optimus
cache keyed by the mesh hash and the settings; the same mesh is never decomposed twice.

Meshes that are already (nearly) convex, such as a can or a box, skip CoACD: their hull
*is* the decomposition.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import trimesh

from optimus_envs.assets.cache import cache_root
from optimus_envs.errors import InvalidInputError
from optimus_envs.objects.asset import mesh_hash

DECOMPOSITION_VERSION = 1
# volume / hull volume above which a mesh counts as convex (tessellation noise aside).
CONVEX_VOLUME_RATIO = 0.985


@dataclass(frozen=True)
class DecompositionSettings:
    """CoACD parameters; part of the cache key, so changing one re-decomposes.

    ``threshold`` is CoACD's concavity bound (smaller: more, tighter parts). 0.05 keeps a
    mug's 4 mm walls as separate hulls; the MCTS budget is reduced from CoACD's defaults
    (150 iterations, depth 3), which on our meshes changed the part count by at most one
    while halving the time.
    """

    threshold: float = 0.05
    max_convex_hull: int = 32
    preprocess_resolution: int = 50
    mcts_iterations: int = 60
    mcts_max_depth: int = 2
    max_ch_vertex: int = 64
    seed: int = 0

    def key(self) -> str:
        payload = json.dumps({**asdict(self), "version": DECOMPOSITION_VERSION}, sort_keys=True)
        return hashlib.sha256(payload.encode()).hexdigest()[:8]


@dataclass(frozen=True)
class ConvexDecomposition:
    """Convex parts (vertex arrays in the object frame) of one mesh."""

    mesh_hash: str
    parts: tuple[np.ndarray, ...]
    used_coacd: bool

    def hulls(self) -> list[trimesh.Trimesh]:
        return [trimesh.convex.convex_hull(p) for p in self.parts]


def decomposition_cache_dir() -> Path:
    path = cache_root() / "objects" / "coacd"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _cache_path(digest: str, settings: DecompositionSettings) -> Path:
    return decomposition_cache_dir() / f"{digest}-{settings.key()}.npz"


def is_convex(mesh: trimesh.Trimesh) -> bool:
    return float(mesh.volume) >= CONVEX_VOLUME_RATIO * float(mesh.convex_hull.volume)


def _run_coacd(mesh: trimesh.Trimesh, settings: DecompositionSettings) -> list[np.ndarray]:
    import coacd  # imported lazily: only cold builds need it

    # Seconds to tens of seconds, once per mesh: say what is happening (on a terminal).
    if sys.stderr.isatty():
        print("Optimus: decomposing a mesh into convex parts once (CoACD; cached)", file=sys.stderr)

    coacd.set_log_level("error")
    result = coacd.run_coacd(
        coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
        threshold=settings.threshold,
        max_convex_hull=settings.max_convex_hull,
        preprocess_resolution=settings.preprocess_resolution,
        mcts_iterations=settings.mcts_iterations,
        mcts_max_depth=settings.mcts_max_depth,
        max_ch_vertex=settings.max_ch_vertex,
        seed=settings.seed,
    )
    return [np.asarray(vertices, np.float64) for vertices, _faces in result]


def _load(path: Path, digest: str) -> ConvexDecomposition:
    try:
        with np.load(path) as archive:
            count = int(archive["count"])
            parts = tuple(archive[f"part_{i}"] for i in range(count))
            used_coacd = bool(archive["used_coacd"])
    except (OSError, KeyError, ValueError) as error:
        raise InvalidInputError(
            f"The cached decomposition {path} is corrupt ({error}). Delete it and rebuild "
            "with `optimus-objects build`."
        ) from None
    if not parts or any(p.ndim != 2 or p.shape[1] != 3 or len(p) < 4 for p in parts):
        raise InvalidInputError(f"The cached decomposition {path} has malformed parts; delete it.")
    return ConvexDecomposition(digest, parts, used_coacd)


def decompose(
    mesh: trimesh.Trimesh, settings: DecompositionSettings | None = None
) -> ConvexDecomposition:
    """The convex decomposition of ``mesh``, from the cache or freshly computed (and cached)."""
    settings = settings or DecompositionSettings()
    digest = mesh_hash(mesh)
    path = _cache_path(digest, settings)
    if path.exists():
        return _load(path, digest)
    if not mesh.is_watertight:
        raise InvalidInputError(
            "Convex decomposition needs a watertight mesh; repair it first (for example "
            "with manifold3d) or drop the object."
        )
    used_coacd = not is_convex(mesh)
    if used_coacd:
        parts = _run_coacd(mesh, settings)
    else:
        parts = [np.asarray(mesh.convex_hull.vertices, np.float64)]
    arrays = {f"part_{i}": p for i, p in enumerate(parts)}
    # Write to a temporary name and rename, so an interrupted build never leaves a
    # truncated file that later loads as a broken decomposition.
    tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez(tmp, count=len(parts), used_coacd=used_coacd, **arrays)
    tmp.replace(path)
    return ConvexDecomposition(digest, tuple(parts), used_coacd)


def is_cached(mesh: trimesh.Trimesh, settings: DecompositionSettings | None = None) -> bool:
    return _cache_path(mesh_hash(mesh), settings or DecompositionSettings()).exists()
