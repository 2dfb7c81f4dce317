"""Convert the Panda's COLLADA visual meshes into decimated, per-colour OBJ parts.

MuJoCo cannot read DAE files, and the full-detail Panda (134k triangles) renders far too
slowly for data generation on a software rasteriser. Each DAE is split by material colour (MuJoCo
ignores OBJ materials, so each colour becomes its own geom with an ``rgba``), merged and
decimated to about 10% of its triangles. The result is cached once per user, keyed by a
hash of the source files and of the conversion settings, and written atomically so that
parallel workers never see half a cache.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from tqdm import tqdm

from optimus_envs.assets.cache import cache_root
from optimus_envs.errors import MissingFileError

# Bump when the conversion itself changes, so stale caches are not reused.
_CONVERTER_VERSION = 1
DEFAULT_KEEP_FRACTION = 0.1
# Parts this small are kept whole: decimating them saves nothing and shreds them.
_MIN_FACES_TO_DECIMATE = 200


@dataclass(frozen=True)
class VisualPart:
    """One single-colour OBJ mesh of a link's visual."""

    obj_path: Path
    rgba: tuple[float, float, float, float]
    num_faces: int


def _part_colour(mesh: trimesh.Trimesh) -> tuple[int, int, int, int]:
    visual = mesh.visual
    material = getattr(visual, "material", None)
    colour = getattr(material, "main_color", None)
    if colour is None and getattr(visual, "kind", None) == "face":
        colour = np.asarray(visual.face_colors).mean(axis=0)
    if colour is None:
        colour = (200, 200, 200, 255)
    return tuple(int(c) for c in np.asarray(colour, dtype=float)[:4])  # type: ignore[return-value]


def _decimate(mesh: trimesh.Trimesh, keep_fraction: float) -> trimesh.Trimesh:
    # Vertices must be merged first: COLLADA duplicates them per face and the
    # decimator would otherwise tear the surface apart.
    mesh = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces, process=True)
    mesh.merge_vertices()
    if len(mesh.faces) < _MIN_FACES_TO_DECIMATE:
        return mesh
    target = max(_MIN_FACES_TO_DECIMATE // 2, int(len(mesh.faces) * keep_fraction))
    return mesh.simplify_quadric_decimation(face_count=target)


def convert_dae(dae_path: Path, out_dir: Path, keep_fraction: float) -> list[VisualPart]:
    """Split one DAE into decimated OBJ parts, one per distinct colour, in ``out_dir``."""
    scene = trimesh.load(dae_path, force="scene")
    by_colour: dict[tuple[int, int, int, int], list[trimesh.Trimesh]] = defaultdict(list)
    for mesh in scene.dump():
        by_colour[_part_colour(mesh)].append(mesh)
    parts = []
    for index, (colour, meshes) in enumerate(sorted(by_colour.items())):
        merged = trimesh.util.concatenate(meshes)
        decimated = _decimate(merged, keep_fraction)
        obj_path = out_dir / f"{dae_path.stem}_{index}.obj"
        decimated.export(obj_path, file_type="obj", include_normals=False, include_texture=False)
        rgba = tuple(round(c / 255.0, 4) for c in colour)
        parts.append(VisualPart(obj_path, rgba, len(decimated.faces)))  # type: ignore[arg-type]
    return parts


def _source_key(dae_files: list[Path], keep_fraction: float) -> str:
    digest = hashlib.sha256(f"v{_CONVERTER_VERSION}:{keep_fraction}".encode())
    for path in dae_files:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _read_manifest(directory: Path) -> dict[str, list[VisualPart]]:
    manifest = json.loads((directory / "manifest.json").read_text())
    return {
        link: [
            VisualPart(directory / p["obj"], tuple(p["rgba"]), p["faces"])  # type: ignore[arg-type]
            for p in parts
        ]
        for link, parts in manifest.items()
    }


def load_visual_parts(
    visual_dir: Path, keep_fraction: float = DEFAULT_KEEP_FRACTION
) -> dict[str, list[VisualPart]]:
    """Decimated visual parts for every DAE in ``visual_dir``, keyed by file stem.

    The first call converts (about a second); later calls read the cache.
    """
    dae_files = sorted(visual_dir.glob("*.dae"))
    if not dae_files:
        raise MissingFileError(f"No .dae visual meshes in {visual_dir}.")
    final_dir = cache_root() / "panda_visual" / _source_key(dae_files, keep_fraction)
    if (final_dir / "manifest.json").is_file():
        return _read_manifest(final_dir)

    final_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".staging-", dir=final_dir.parent))
    try:
        manifest = {}
        progress = tqdm(
            dae_files,
            desc=f"Optimus: converting the Panda's meshes once (cache: {final_dir.parent})",
            unit="mesh",
            leave=False,
        )
        for dae in progress:
            parts = convert_dae(dae, staging, keep_fraction)
            manifest[dae.stem] = [
                {"obj": p.obj_path.name, "rgba": list(p.rgba), "faces": p.num_faces} for p in parts
            ]
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1))
        try:
            os.rename(staging, final_dir)
        except OSError:
            # Another process committed the same cache first; theirs is identical.
            if not (final_dir / "manifest.json").is_file():
                raise
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    return _read_manifest(final_dir)
