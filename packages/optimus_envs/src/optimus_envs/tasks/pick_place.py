"""The PickPlace family (paper appendix "Environments"): household objects to platforms
and bins.

- ``PickPlace-1/-19/-72``: one object from the named library set, drawn per episode, goes
  from the left platform to the right one (each 25 x 25 cm, centres 50 cm apart).
- ``PickPlaceTwo/Three/Four``: a basket, a vase, a magnet and a cup (the first 2, 3 or 4),
  each on its own 15 x 15 cm platform, each going to its own 20 x 20 cm bin.
- ``PickPlaceBins``: robosuite's PickPlace analogue: a milk carton, a soda can, a cereal
  box and a bread loaf start together in one 38 x 34 cm bin; each goes to its own 22 x 22 cm bin.

Objects are library objects (:mod:`optimus_envs.objects`): MuJoCo meshes with their CoACD
parts, and the oracle carries their validated grasp sets. Bins are a floor (the support
the goal names) and four 5 cm walls (obstacles).
"""

from __future__ import annotations

import numpy as np

from optimus_envs.errors import InvalidInputError
from optimus_envs.objects.catalog import TASK_OBJECTS
from optimus_envs.objects.library import load_object, object_set
from optimus_envs.scene.elements import BinSpec, FixedBoxSpec, MeshObjectSpec
from optimus_envs.scene.layout import TABLE, TABLE_TOP_Z, WORKSPACE_CENTER
from optimus_envs.tasks.base import ObjectPlacement, Task
from optimus_envs.tasks.footprints import sample_footprints
from optimus_envs.world_state import Fact

PLATFORM_SIZE = 0.25
PLATFORM_SPACING = 0.5  # between the platform centres (m)
PLATFORM_THICKNESS = 0.03
# Objects start this far above the platform and settle during the env's reset.
DROP_CLEARANCE = 0.002
OBJECT_SLOT = "object"


def _platform(name: str, y: float, rgba: tuple[float, float, float, float]) -> FixedBoxSpec:
    half = PLATFORM_SIZE / 2
    return FixedBoxSpec(
        name=name,
        center=(WORKSPACE_CENTER[0], y, TABLE_TOP_Z + PLATFORM_THICKNESS / 2),
        half_extents=(half, half, PLATFORM_THICKNESS / 2),
        rgba=rgba,
    )


# Left is +y (the robot's left), as seen from behind the robot.
START_PLATFORM = _platform("platform_left", PLATFORM_SPACING / 2, (0.55, 0.55, 0.58, 1.0))
TARGET_PLATFORM = _platform("platform_right", -PLATFORM_SPACING / 2, (0.3, 0.75, 0.75, 1.0))


def footprint_radius(spec: MeshObjectSpec) -> float:
    vertices = np.asarray(spec.asset.mesh.vertices)
    return float(np.hypot(vertices[:, 0], vertices[:, 1]).max())


def uniform_on_platform(
    rng: np.random.Generator, platform: FixedBoxSpec, radius: float
) -> tuple[float, float]:
    """A uniform position whose footprint disc stays on ``platform`` (centre if too big)."""
    (cx, cy, _), (hx, hy, _) = platform.center, platform.half_extents
    room_x, room_y = max(hx - radius, 0.0), max(hy - radius, 0.0)
    return float(cx + rng.uniform(-room_x, room_x)), float(cy + rng.uniform(-room_y, room_y))


class PickPlaceTask(Task):
    """Move one library object, drawn from set ``object_set_name``, left to right."""

    default_cameras = ("front_wide", "wrist")

    def __init__(self, object_set_name: str = "1") -> None:
        self.object_set_name = object_set_name
        self.library_names = object_set(object_set_name)
        self.name = f"PickPlace-{object_set_name}"
        # Library objects are built (or loaded from the cache) only when first used.
        self._specs: dict[int, MeshObjectSpec] = {}

    @property
    def num_variants(self) -> int:
        return len(self.library_names)

    def object_spec(self, variant: int) -> MeshObjectSpec:
        self._check_variant(variant)
        if variant not in self._specs:
            library_object = load_object(self.library_names[variant])
            self._specs[variant] = MeshObjectSpec(OBJECT_SLOT, library_object)
        return self._specs[variant]

    def objects_for(self, variant: int) -> tuple[MeshObjectSpec, ...]:
        return (self.object_spec(variant),)

    @property
    def objects(self) -> tuple[MeshObjectSpec, ...]:
        return self.objects_for(0)

    @property
    def surfaces(self) -> tuple[FixedBoxSpec, ...]:
        return (TABLE, START_PLATFORM, TARGET_PLATFORM)

    def goal(self) -> tuple[Fact, ...]:
        return (("On", OBJECT_SLOT, TARGET_PLATFORM.name),)

    @property
    def instruction(self) -> str:
        return "move the object from the grey platform to the teal platform"

    def sample_placements(
        self, rng: np.random.Generator, variant: int = 0, parameters: np.ndarray | None = None
    ) -> dict[str, ObjectPlacement]:
        spec = self.object_spec(variant)
        x, y = uniform_on_platform(rng, START_PLATFORM, footprint_radius(spec))
        z = START_PLATFORM.top_z + DROP_CLEARANCE
        return {OBJECT_SLOT: ObjectPlacement((x, y, z), float(rng.uniform(0, 2 * np.pi)))}


# --- multi-object pick and place into bins ------------------------------------------------

SMALL_PLATFORM_SIZE = 0.15
BIN_SIZE = 0.2
# 2 x 2 grids: platforms on the robot's left, bins on its right, nearest first.
_PLATFORM_CENTRES = ((0.40, 0.17), (0.40, 0.35), (0.59, 0.17), (0.59, 0.35))
_BIN_CENTRES = ((0.40, -0.18), (0.40, -0.40), (0.62, -0.18), (0.62, -0.40))
_BIN_COLOURS = (
    (0.85, 0.35, 0.3, 1.0),
    (0.35, 0.6, 0.85, 1.0),
    (0.45, 0.75, 0.4, 1.0),
    (0.9, 0.75, 0.3, 1.0),
)
MULTI_OBJECT_ROLES = ("basket", "vase", "magnet", "cup")
GROCERY_ROLES = ("milk_carton", "soda_can", "cereal_box", "bread")


def _small_platform(index: int) -> FixedBoxSpec:
    x, y = _PLATFORM_CENTRES[index]
    half = SMALL_PLATFORM_SIZE / 2
    return FixedBoxSpec(
        name=f"platform_{index}",
        center=(x, y, TABLE_TOP_Z + PLATFORM_THICKNESS / 2),
        half_extents=(half, half, PLATFORM_THICKNESS / 2),
        rgba=(0.55, 0.55, 0.58, 1.0),
    )


def _bin(
    index: int,
    centres: tuple[tuple[float, float], ...] = _BIN_CENTRES,
    size: float = BIN_SIZE,
) -> BinSpec:
    return BinSpec(f"bin_{index}", centres[index], (size, size), TABLE_TOP_Z, _BIN_COLOURS[index])


def _region(surface: FixedBoxSpec) -> tuple[float, float, float, float]:
    (cx, cy, _), (hx, hy, _) = surface.center, surface.half_extents
    return (cx - hx, cx + hx, cy - hy, cy + hy)


def _half_sizes(spec: MeshObjectSpec) -> tuple[float, float]:
    extents = spec.asset.mesh.extents
    return float(extents[0] / 2), float(extents[1] / 2)


class _BinsTask(Task):
    """Shared by the bin tasks: fixed library objects, each to its own bin."""

    default_cameras = ("front_wide", "wrist")

    def __init__(self, roles: tuple[str, ...], bins: tuple[BinSpec, ...]) -> None:
        self.roles = roles
        self.bins = bins
        self._objects = tuple(
            MeshObjectSpec(role, load_object(TASK_OBJECTS[role])) for role in roles
        )

    @property
    def objects(self) -> tuple[MeshObjectSpec, ...]:
        return self._objects

    @property
    def obstacles(self) -> tuple[FixedBoxSpec, ...]:
        return tuple(wall for b in self.bins for wall in b.walls())

    def goal(self) -> tuple[Fact, ...]:
        return tuple(("On", role, b.name) for role, b in zip(self.roles, self.bins, strict=True))

    def _placements(
        self, rng: np.random.Generator, supports: list[FixedBoxSpec]
    ) -> dict[str, ObjectPlacement]:
        layout = sample_footprints(
            rng, [_half_sizes(o) for o in self._objects], [_region(s) for s in supports]
        )
        return {
            obj.name: ObjectPlacement((f.x, f.y, support.top_z + DROP_CLEARANCE), f.yaw)
            for obj, support, f in zip(self._objects, supports, layout, strict=True)
        }


class MultiPickPlaceTask(_BinsTask):
    """PickPlaceTwo/Three/Four: a basket, vase, magnet and cup, each from its platform to
    its own bin."""

    def __init__(self, num_objects: int) -> None:
        if not 2 <= num_objects <= 4:
            raise InvalidInputError(f"num_objects must be 2, 3 or 4, got {num_objects}.")
        bins = tuple(_bin(i) for i in range(num_objects))
        super().__init__(MULTI_OBJECT_ROLES[:num_objects], bins)
        self.name = {2: "PickPlaceTwo", 3: "PickPlaceThree", 4: "PickPlaceFour"}[num_objects]
        self.platforms = tuple(_small_platform(i) for i in range(num_objects))

    @property
    def surfaces(self) -> tuple[FixedBoxSpec, ...]:
        return (TABLE, *self.platforms, *(b.floor() for b in self.bins))

    @property
    def instruction(self) -> str:
        return f"put the {', '.join(self.roles)} each into its own bin"

    def sample_placements(
        self, rng: np.random.Generator, variant: int = 0, parameters: np.ndarray | None = None
    ) -> dict[str, ObjectPlacement]:
        self._check_variant(variant)
        return self._placements(rng, list(self.platforms))


# robosuite's source bin is 39 x 49 cm; four groceries at random yaws need about this much
# (at 30 x 30 cm only 2 in 20 random layouts fit), and every corner stays within reach.
SOURCE_BIN = BinSpec("bin_source", (0.5, 0.27), (0.38, 0.34), TABLE_TOP_Z, (0.6, 0.5, 0.4, 1.0))
# 22 cm bins (robosuite's are 20 x 25 cm), so the 17 cm loaf and cereal box fit at a
# moderate angle, not only exactly aligned.
GROCERY_BIN_SIZE = 0.22
_GROCERY_BIN_CENTRES = ((0.40, -0.17), (0.40, -0.41), (0.64, -0.17), (0.64, -0.41))


class PickPlaceBinsTask(_BinsTask):
    """robosuite's PickPlace analogue: four groceries start together in one bin, each goes
    to its own bin."""

    name = "PickPlaceBins"

    def __init__(self) -> None:
        bins = tuple(_bin(i, _GROCERY_BIN_CENTRES, GROCERY_BIN_SIZE) for i in range(4))
        super().__init__(GROCERY_ROLES, bins)

    @property
    def obstacles(self) -> tuple[FixedBoxSpec, ...]:
        return (*super().obstacles, *SOURCE_BIN.walls())

    @property
    def surfaces(self) -> tuple[FixedBoxSpec, ...]:
        return (TABLE, SOURCE_BIN.floor(), *(b.floor() for b in self.bins))

    @property
    def instruction(self) -> str:
        return "sort the milk, the soda can, the cereal and the bread into their own bins"

    def sample_placements(
        self, rng: np.random.Generator, variant: int = 0, parameters: np.ndarray | None = None
    ) -> dict[str, ObjectPlacement]:
        self._check_variant(variant)
        return self._placements(rng, [SOURCE_BIN.floor()] * len(self.roles))
