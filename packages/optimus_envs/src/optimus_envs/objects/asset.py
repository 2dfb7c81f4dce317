"""One object of the library: its visual mesh, material and provenance.

Every source of objects (the procedural catalog, an imported ShapeNet model) produces an
:class:`ObjectAsset`; decomposition, grasp generation and the MuJoCo builder consume it.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
import trimesh

from optimus_envs.errors import InvalidInputError

RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class Material:
    """Bulk density (kg/m^3), sliding friction coefficient and display colour."""

    name: str
    density: float
    friction: float
    rgba: RGBA

    def __post_init__(self) -> None:
        if self.density <= 0 or self.friction <= 0:
            raise InvalidInputError(
                f"Material {self.name!r}: density and friction must be positive."
            )


def mesh_hash(mesh: trimesh.Trimesh) -> str:
    """A stable content hash of a mesh (vertices rounded to 1 micron, and faces).

    Rounding makes the hash independent of float noise below what any physics cares
    about, so the same generator and seed give the same hash on every machine.
    """
    digest = hashlib.sha256()
    digest.update(np.round(np.asarray(mesh.vertices, np.float64) * 1e6).astype(np.int64).tobytes())
    digest.update(np.asarray(mesh.faces, np.int64).tobytes())
    return digest.hexdigest()[:16]


@dataclass(frozen=True, eq=False)
class ObjectAsset:
    """A graspable household object.

    ``mesh`` is watertight, in metres, in the *object frame*: upright as it would stand on
    a table, its bounding box centred in x and y, its lowest point at z = 0.
    """

    name: str
    category: str
    mesh: trimesh.Trimesh
    material: Material
    source: str = "procedural"  # or "shapenet"
    source_id: str = ""  # e.g. the ShapeNet model id

    @property
    def mass(self) -> float:
        return float(self.mesh.volume * self.material.density)

    @property
    def mesh_hash(self) -> str:
        return mesh_hash(self.mesh)
