"""Plain descriptions of what a task puts in the scene, independent of MuJoCo."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from optimus_envs.errors import InvalidInputError
from optimus_envs.objects.shelf import SHELF_CLEARANCE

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
    """A static box whose top face is a support surface (table, platform, shelf rung).

    ``clearance_above`` is the free height over the top face up to the next board (a
    shelf's rung above), None where it is open: planners read it to approach from the
    side. ``support_group`` names supports that exclude one another: an object resting on
    one of a group must touch no other (a shelf's rungs).
    """

    name: str
    center: Vec3
    half_extents: Vec3
    rgba: RGBA
    clearance_above: float | None = None
    support_group: str | None = None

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


RUNG_NAMES = ("rung_bottom", "rung_middle", "rung_top")


@dataclass(frozen=True)
class ShelfSpec:
    """A shelf standing on the table, open towards the robot (-x): three rungs, two side
    walls and a back panel, each a static box.

    ``front_x`` is the x of the open front, ``width`` and ``depth`` the rungs' inner size
    (along y and x) and ``height`` the walls' height above ``base_z`` (the table top).
    The rungs divide the height evenly: the bottom one lies on the table, and each rung
    is about ``height / 3`` above the one below (a 1 m shelf leaves 0.31 m between
    rungs, where a hand from above cannot enter), but never closer than the clearance
    the shelf grasps were validated for (:data:`~optimus_envs.objects.shelf.
    SHELF_CLEARANCE`): a shorter shelf keeps that spacing and more room above its top rung.
    """

    front_x: float
    center_y: float
    base_z: float
    height: float = 1.0
    width: float = 0.5
    depth: float = 0.25
    board_thickness: float = 0.02
    wall_thickness: float = 0.02
    rgba: RGBA = (0.62, 0.47, 0.33, 1.0)

    def __post_init__(self) -> None:
        if min(self.height, self.width, self.depth) <= 0:
            raise InvalidInputError(f"Shelf sizes must be positive, got {self}.")

    @property
    def spacing(self) -> float:
        """Height from one rung's top face to the next one's."""
        even = (self.height - self.board_thickness) / len(RUNG_NAMES)
        return max(even, SHELF_CLEARANCE + self.board_thickness)

    @property
    def clearance(self) -> float:
        """Free height between a rung's top face and the underside of the rung above."""
        return self.spacing - self.board_thickness

    def rung_top_z(self, level: int) -> float:
        return self.base_z + self.board_thickness + level * self.spacing

    def rungs(self) -> tuple[FixedBoxSpec, ...]:
        """``rung_bottom``, ``rung_middle`` and ``rung_top``: supports, one group."""
        t = self.board_thickness
        cx = self.front_x + self.depth / 2
        half = (self.depth / 2, self.width / 2, t / 2)
        shade = tuple(c * 1.08 for c in self.rgba[:3])
        return tuple(
            FixedBoxSpec(
                name,
                (cx, self.center_y, self.rung_top_z(level) - t / 2),
                half,
                (*shade, self.rgba[3]),  # type: ignore[arg-type]
                clearance_above=self.clearance if level < len(RUNG_NAMES) - 1 else None,
                support_group="shelf_rungs",
            )
            for level, name in enumerate(RUNG_NAMES)
        )

    def walls(self) -> tuple[FixedBoxSpec, ...]:
        """The side walls (``shelf_wall_left`` at +y, ``shelf_wall_right``) and
        ``shelf_back``: obstacles."""
        t, h = self.wall_thickness, self.height
        z = self.base_z + h / 2
        outer_depth = self.depth + t
        cx = self.front_x + outer_depth / 2
        side = (outer_depth / 2, t / 2, h / 2)
        offset = self.width / 2 + t / 2
        return (
            FixedBoxSpec("shelf_wall_left", (cx, self.center_y + offset, z), side, self.rgba),
            FixedBoxSpec("shelf_wall_right", (cx, self.center_y - offset, z), side, self.rgba),
            FixedBoxSpec(
                "shelf_back",
                (self.front_x + self.depth + t / 2, self.center_y, z),
                (t / 2, self.width / 2, h / 2),
                self.rgba,
            ),
        )
