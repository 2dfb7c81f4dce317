"""Real ShapeNetSem objects with their ACRONYM grasps, as :class:`ObjectAsset` + :class:`GraspSet`.

Neither data set can be redistributed, so both live outside the repository and are found
through two environment variables (see :func:`shapenet_dirs`). The expected layout follows
ACRONYM's README ("Using the full ACRONYM dataset")::

    $OPTIMUS_ACRONYM_DIR/                 the extracted acronym.tar.gz
        grasps/<Category>_<ShapeNetId>_<scale>.h5
    $OPTIMUS_SHAPENET_DIR/                the mesh root that each file's object/file is relative to
        meshes/<Category>/<ShapeNetId>.obj
        metadata.csv                      optional: ShapeNetSem's, for per-model up vectors

``<Category>`` is ShapeNetSem's category as ACRONYM spells it (``Mug``, ``1Shelves``), ``<scale>``
the factor from the file name (the file's ``object/scale`` is the one used). The ``meshes`` are
ShapeNetSem's models made watertight as ACRONYM prescribes: ``manifold model.obj temp.obj -s``
then ``simplify -i temp.obj -o model.obj -m -r 0.02`` (github.com/hjwdzh/Manifold); meshes that
are still not watertight are skipped with a warning. Grasp files directly in
``$OPTIMUS_ACRONYM_DIR`` (without ``grasps/``) are accepted as well.

Frames. ACRONYM's grasps are in the frame of the mesh file after scaling. ShapeNetSem models are
z-up in that frame: ACRONYM's example mug (data/examples/meshes/Mug/10f6e09...obj in
NVlabs/acronym) has its axis along z, its base at z = 191 and rim at z = 568 (file units). Where
ShapeNetSem's ``metadata.csv`` gives a model another ``up`` vector we honour it. We rotate that
up vector onto +z and translate the bounding box to our object frame (centred in x and y, lowest
point at z = 0), and apply exactly the same rigid transform to the grasps.
"""

from __future__ import annotations

import csv
import hashlib
import logging
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh

from optimus_envs.errors import InvalidInputError, MissingFileError
from optimus_envs.objects.acronym import AcronymObjectInfo, GraspSet, read_acronym_h5
from optimus_envs.objects.asset import Material, ObjectAsset

SHAPENET_DIR_ENV_VAR = "OPTIMUS_SHAPENET_DIR"
ACRONYM_DIR_ENV_VAR = "OPTIMUS_ACRONYM_DIR"

# ShapeNetSem's convention for models whose metadata names no other up vector (see module doc).
DEFAULT_UP = (0.0, 0.0, 1.0)

_log = logging.getLogger(__name__)


def shapenet_dirs() -> tuple[Path, Path] | None:
    """``(shapenet_dir, acronym_dir)`` from the environment, or None if either is unset.

    Raises ``FileNotFoundError`` naming the variable when it is set to a missing directory, so
    a typo is not mistaken for "no ShapeNet configured".
    """
    values = {
        name: os.environ.get(name, "") for name in (SHAPENET_DIR_ENV_VAR, ACRONYM_DIR_ENV_VAR)
    }
    if not all(values.values()):
        return None
    dirs = []
    for name, value in values.items():
        path = Path(value).expanduser()
        if not path.is_dir():
            raise MissingFileError(
                f"{name}={value!r} is not a directory. Point it at the extracted data "
                f"(see optimus_envs.objects.shapenet for the layout) or unset it."
            )
        dirs.append(path)
    return dirs[0], dirs[1]


def load_shapenet_assets(
    shapenet_dir: str | Path,
    acronym_dir: str | Path,
    categories: tuple[str, ...] | None = None,
    limit: int | None = None,
) -> list[tuple[ObjectAsset, GraspSet]]:
    """Load ACRONYM grasp files and their meshes, in our object frame, in sorted file order.

    ``categories`` keeps only those ACRONYM categories (case-insensitive); ``limit`` stops after
    that many assets. Corrupt grasp files raise ``ValueError``; a missing mesh raises
    ``FileNotFoundError``; meshes that are not watertight are skipped with a warning.
    """
    shapenet_dir, acronym_dir = Path(shapenet_dir), Path(acronym_dir)
    wanted = None if categories is None else {c.lower() for c in categories}
    up_vectors = _read_up_vectors(shapenet_dir / "metadata.csv")
    results: list[tuple[ObjectAsset, GraspSet]] = []
    for grasp_file in _grasp_files(acronym_dir):
        if limit is not None and len(results) >= limit:
            break
        category, model_id = _parse_grasp_name(grasp_file)
        if wanted is not None and category.lower() not in wanted:
            continue
        grasps, info = read_acronym_h5(grasp_file)
        if Path(info.mesh_file).stem != model_id:
            raise InvalidInputError(
                f"{grasp_file}: object/file {info.mesh_file!r} is not model {model_id!r} of "
                "the file name; the file is mislabelled, re-download it."
            )
        loaded = _load_object(grasp_file, shapenet_dir, info, up_vectors.get(model_id, DEFAULT_UP))
        if loaded is None:
            continue
        mesh, object_T_mesh = loaded
        name = f"{category}_{model_id[:8]}".lower()
        asset = ObjectAsset(
            name=name,
            category=category.lower(),
            mesh=mesh,
            material=_material(name, model_id, info, mesh),
            source="shapenet",
            source_id=model_id,
        )
        results.append((asset, grasps.transformed(object_T_mesh)))
    return results


def object_frame_transform(mesh: trimesh.Trimesh, up: Sequence[float] = DEFAULT_UP) -> np.ndarray:
    """The rigid transform from a (scaled) mesh's frame to our object frame.

    It turns ``up`` onto +z, then centres the bounding box in x and y and puts its lowest point
    at z = 0. Rigid, so grasps stay grasps when it is applied to them.
    """
    up = np.asarray(up, np.float64)
    if up.shape != (3,) or np.linalg.norm(up) < 1e-9:
        raise InvalidInputError(f"Up vector must be a non-zero 3-vector, got {up}.")
    transform = trimesh.geometry.align_vectors(up / np.linalg.norm(up), [0.0, 0.0, 1.0])
    vertices = trimesh.transform_points(mesh.vertices, transform)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    transform[:3, 3] -= [(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]]
    return transform


def _grasp_files(acronym_dir: Path) -> list[Path]:
    grasp_dir = acronym_dir / "grasps"
    return sorted((grasp_dir if grasp_dir.is_dir() else acronym_dir).glob("*.h5"))


def _parse_grasp_name(grasp_file: Path) -> tuple[str, str]:
    # rsplit, because the id and scale never contain "_" while a category might.
    parts = grasp_file.stem.rsplit("_", 2)
    try:
        if len(parts) != 3 or not parts[0] or not parts[1]:
            raise ValueError
        float(parts[2])
    except ValueError:
        raise InvalidInputError(
            f"{grasp_file}: not an ACRONYM grasp file name <Category>_<ShapeNetId>_<scale>.h5; "
            "rename it or remove it from the grasp directory."
        ) from None
    return parts[0], parts[1]


def _load_object(
    grasp_file: Path, shapenet_dir: Path, info: AcronymObjectInfo, up: Sequence[float]
) -> tuple[trimesh.Trimesh, np.ndarray] | None:
    """The scaled mesh in our object frame and that frame's pose of the mesh file's frame."""
    mesh_path = shapenet_dir / info.mesh_file
    if not mesh_path.is_file():
        raise MissingFileError(
            f"{grasp_file} needs the mesh {mesh_path}, which is missing. Put ShapeNetSem's "
            f"watertight meshes under ${SHAPENET_DIR_ENV_VAR}/meshes/<Category>/<id>.obj "
            "(see optimus_envs.objects.shapenet)."
        )
    mesh = trimesh.load(mesh_path, force="mesh")
    if not isinstance(mesh, trimesh.Trimesh) or not mesh.is_watertight:
        _log.warning(
            "Skipping %s: its mesh %s is not watertight (run Manifold on it as ACRONYM's README "
            "says).",
            grasp_file,
            mesh_path,
        )
        return None
    if mesh.volume < 0:
        # Closed but inside out (faces wound inwards): the volume, and with it the mass, would
        # come out negative.
        mesh.invert()
    mesh.apply_scale(info.scale)
    object_T_mesh = object_frame_transform(mesh, up)
    mesh.apply_transform(object_T_mesh)
    return mesh, object_T_mesh


def _material(name: str, model_id: str, info: AcronymObjectInfo, mesh: trimesh.Trimesh) -> Material:
    # ACRONYM simulated each object with a mass; where the file has no density, the density
    # that gives the same mass for this (scaled, watertight) mesh reproduces its physics.
    density = info.density if info.density is not None else info.mass / float(mesh.volume)
    # A fixed colour per model, so that renders are reproducible and objects tell apart.
    shade = np.frombuffer(hashlib.sha256(model_id.encode()).digest()[:3], np.uint8) / 255.0
    r, g, b = (0.25 + 0.6 * shade).tolist()
    return Material(name=name, density=density, friction=info.friction, rgba=(r, g, b, 1.0))


def _read_up_vectors(metadata_csv: Path) -> dict[str, tuple[float, float, float]]:
    """Model id -> up vector from ShapeNetSem's ``metadata.csv``, where one is given.

    Its rows name models ``wss.<id>`` in ``fullId`` and write vectors as ``0\\,0\\,1`` (commas
    escaped with backslashes); quoted fields are read as well.
    """
    if not metadata_csv.is_file():
        return {}
    up_vectors = {}
    with metadata_csv.open(newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f, escapechar="\\"):
            model_id = (row.get("fullId") or "").removeprefix("wss.")
            text = (row.get("up") or "").replace("\\", "").strip()
            if not model_id or not text:
                continue
            try:
                vector = tuple(float(v) for v in text.split(","))
            except ValueError:
                vector = ()
            if len(vector) != 3 or not any(vector):
                raise InvalidInputError(
                    f"{metadata_csv}: model {model_id} has up vector {text!r}, expected three "
                    "comma-separated numbers; fix or remove the row."
                )
            up_vectors[model_id] = vector
    return up_vectors
