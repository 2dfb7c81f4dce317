"""Plain descriptions of what a task puts in the scene, independent of MuJoCo."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from optimus_envs.errors import InvalidInputError

if TYPE_CHECKING:
    from optimus_envs.objects.asset import ObjectAsset
    from optimus_envs.objects.decomposition import ConvexDecomposition
    from optimus_envs.objects.library_object import LibraryObject

Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class BoxObjectSpec:
    """A movable box on a free joint (the Stack family's blocks)."""

    name: str
    half_extents: Vec3
    rgba: RGBA
    mass: float
    friction: Vec3 = (1.0, 0.005, 0.0001)

    def __post_init__(self) -> None:
        if min(self.half_extents) <= 0 or self.mass <= 0:
            raise InvalidInputError(f"{self.name}: half-extents and mass must be positive.")


@dataclass(frozen=True, eq=False)
class MeshObjectSpec:
    """A movable object of the household library, named ``name`` in the scene."""

    name: str
    library_object: LibraryObject
    rgba: RGBA | None = None  # None: the library object's own colour

    @property
    def asset(self) -> ObjectAsset:
        return self.library_object.asset

    @property
    def decomposition(self) -> ConvexDecomposition:
        return self.library_object.decomposition

    @property
    def mass(self) -> float:
        return self.library_object.asset.mass

    @property
    def friction(self) -> float:
        return self.library_object.asset.material.friction

    @property
    def colour(self) -> RGBA:
        return self.rgba or self.library_object.asset.material.rgba


ObjectSpec = BoxObjectSpec | MeshObjectSpec


@dataclass(frozen=True)
class FixedBoxSpec:
    """A static box whose top face is a support surface (table, platform)."""

    name: str
    center: Vec3
    half_extents: Vec3
    rgba: RGBA

    @property
    def top_z(self) -> float:
        return self.center[2] + self.half_extents[2]


@dataclass(frozen=True)
class CameraSpec:
    """A camera looking from ``pos`` at ``target``; on ``body`` if set, else fixed in the world.

    For body cameras ``pos`` and ``target`` are in the body frame.
    """

    name: str
    pos: Vec3
    target: Vec3
    fovy: float = 45.0
    body: str | None = None


@dataclass(frozen=True)
class BinSpec:
    """An open box on the table: a floor (the support surface, named ``name``) and four walls.

    ``size`` is the outer footprint (x, y); the walls stand inside it.
    """

    name: str
    center_xy: tuple[float, float]
    size: tuple[float, float]
    table_z: float
    rgba: RGBA
    wall_height: float = 0.05
    wall_thickness: float = 0.01
    floor_thickness: float = 0.01

    def floor(self) -> FixedBoxSpec:
        (cx, cy), (sx, sy) = self.center_xy, self.size
        t = self.wall_thickness
        return FixedBoxSpec(
            name=self.name,
            center=(cx, cy, self.table_z + self.floor_thickness / 2),
            half_extents=(sx / 2 - t, sy / 2 - t, self.floor_thickness / 2),
            rgba=self.rgba,
        )

    def walls(self) -> tuple[FixedBoxSpec, ...]:
        (cx, cy), (sx, sy) = self.center_xy, self.size
        t, h = self.wall_thickness, self.wall_height
        z = self.table_z + h / 2
        shade = (self.rgba[0] * 0.8, self.rgba[1] * 0.8, self.rgba[2] * 0.8, self.rgba[3])
        return (
            FixedBoxSpec(
                f"{self.name}_wall_px", (cx + sx / 2 - t / 2, cy, z), (t / 2, sy / 2, h / 2), shade
            ),
            FixedBoxSpec(
                f"{self.name}_wall_nx", (cx - sx / 2 + t / 2, cy, z), (t / 2, sy / 2, h / 2), shade
            ),
            FixedBoxSpec(
                f"{self.name}_wall_py",
                (cx, cy + sy / 2 - t / 2, z),
                (sx / 2 - t, t / 2, h / 2),
                shade,
            ),
            FixedBoxSpec(
                f"{self.name}_wall_ny",
                (cx, cy - sy / 2 + t / 2, z),
                (sx / 2 - t, t / 2, h / 2),
                shade,
            ),
        )
