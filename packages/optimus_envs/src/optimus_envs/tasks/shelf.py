"""The Shelf family (paper appendix "Shelf", "ShelfReceptacle"): an object from the
lowest rung of a shelf to the middle one.

- ``ShelfPick-1/-19/-72``: one object of the named shelf set per episode, at a uniform
  position and yaw on ``rung_bottom``; the goal is ``On(object, rung_middle)``. The shelf
  is fixed: 1 m tall, rungs 0.5 x 0.25 m (width x depth), its open front 0.55 m ahead of
  the robot's base.
- ``ShelfReceptacle``: the same with the shelf's height, width and depth drawn per
  episode (:class:`ShelfSizes`), a held-out set of sizes reserved for evaluation.

The rungs are supports with ``clearance_above`` (the planner approaches from the side
where a hand from above cannot enter) in one support group (an object resting on the
middle rung must touch no other rung); the side walls and the back panel are obstacles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimus_envs.errors import InvalidInputError, SceneSamplingError
from optimus_envs.objects.catalog import SHELF_OBJECT_SETS
from optimus_envs.objects.library import load_object
from optimus_envs.scene.elements import FixedBoxSpec, MeshObjectSpec, ShelfSpec
from optimus_envs.scene.layout import TABLE, TABLE_TOP_Z
from optimus_envs.tasks.base import ObjectPlacement, Task
from optimus_envs.world_state import Fact

OBJECT_SLOT = "object"
SHELF_FRONT_X = 0.55
# Objects start this far above the rung and settle during the env's reset.
DROP_CLEARANCE = 0.002
# An object's footprint keeps this far from the rung's edges.
EDGE_MARGIN = 0.01
# A hand entering from the front closes its fingers sideways, and its palm reaches this
# far either side of the object's centre (the Panda hand is 0.206 m along its finger
# axis): an object closer to a side wall than this, plus the margin, cannot be grasped.
HAND_HALF_LENGTH = 0.103
SHELF = ShelfSpec(front_x=SHELF_FRONT_X, center_y=0.0, base_z=TABLE_TOP_Z)


def footprint_radius(spec: MeshObjectSpec) -> float:
    vertices = np.asarray(spec.asset.mesh.vertices)
    return float(np.hypot(vertices[:, 0], vertices[:, 1]).max())


def uniform_on_rung(
    rng: np.random.Generator, rung: FixedBoxSpec, radius: float
) -> tuple[float, float]:
    """A uniform position on ``rung`` that a hand from the front can reach: the object's
    footprint disc stays ``EDGE_MARGIN`` inside the rung, and its centre far enough from
    the side walls for the hand's palm (``HAND_HALF_LENGTH``)."""
    (cx, cy, _), (hx, hy, _) = rung.center, rung.half_extents
    room_x = max(hx - radius - EDGE_MARGIN, 0.0)
    room_y = max(hy - max(radius, HAND_HALF_LENGTH) - EDGE_MARGIN, 0.0)
    return float(cx + rng.uniform(-room_x, room_x)), float(cy + rng.uniform(-room_y, room_y))


class ShelfPickTask(Task):
    """Move one library object, drawn from shelf set ``object_set_name``, up one rung."""

    default_cameras = ("shelf_left", "shelf_right", "wrist")
    uses_shelf_grasps = True

    def __init__(self, object_set_name: str = "1", shelf: ShelfSpec = SHELF) -> None:
        if object_set_name not in SHELF_OBJECT_SETS:
            raise InvalidInputError(
                f"Unknown shelf object set {object_set_name!r}; have {sorted(SHELF_OBJECT_SETS)}."
            )
        self.object_set_name = object_set_name
        self.library_names = SHELF_OBJECT_SETS[object_set_name]
        self.name = f"ShelfPick-{object_set_name}"
        self.shelf = shelf
        self._specs: dict[int, MeshObjectSpec] = {}

    @property
    def num_variants(self) -> int:
        return len(self.library_names)

    def object_spec(self, variant: int) -> MeshObjectSpec:
        self._check_variant(variant)
        if variant not in self._specs:
            self._specs[variant] = MeshObjectSpec(
                OBJECT_SLOT, load_object(self.library_names[variant])
            )
        return self._specs[variant]

    def objects_for(self, variant: int) -> tuple[MeshObjectSpec, ...]:
        return (self.object_spec(variant),)

    @property
    def objects(self) -> tuple[MeshObjectSpec, ...]:
        return self.objects_for(0)

    @property
    def surfaces(self) -> tuple[FixedBoxSpec, ...]:
        return (TABLE, *self.shelf.rungs())

    @property
    def obstacles(self) -> tuple[FixedBoxSpec, ...]:
        return self.shelf.walls()

    def goal(self) -> tuple[Fact, ...]:
        return (("On", OBJECT_SLOT, "rung_middle"),)

    @property
    def instruction(self) -> str:
        return "move the object from the bottom shelf to the middle shelf"

    def sample_placements(
        self, rng: np.random.Generator, variant: int = 0, parameters: np.ndarray | None = None
    ) -> dict[str, ObjectPlacement]:
        spec = self.object_spec(variant)
        bottom = self.shelf.rungs()[0]
        x, y = uniform_on_rung(rng, bottom, footprint_radius(spec))
        z = bottom.top_z + DROP_CLEARANCE
        return {OBJECT_SLOT: ObjectPlacement((x, y, z), float(rng.uniform(0, 2 * np.pi)))}


@dataclass(frozen=True)
class ShelfSizes:
    """A shelf's height and its rungs' width and depth (m)."""

    height: float
    width: float
    depth: float

    def as_array(self) -> np.ndarray:
        return np.array([self.height, self.width, self.depth])


# ShelfReceptacle's ranges (paper appendix: "height (.8-1m), rungs: (.5x.25m - .4x.75m)").
# Read literally, the second pair makes a rung 0.75 m deep, whose back half the Panda
# cannot reach from the shelf's open face; we read it as depth x width, the first pair's
# order swapped: rungs from 0.5 x 0.25 m to 0.75 x 0.4 m (width x depth).
HEIGHT_RANGE = (0.8, 1.0)
WIDTH_RANGE = (0.5, 0.75)
DEPTH_RANGE = (0.25, 0.4)
# Held out for evaluation (receptacle_split="eval"); training draws (receptacle_split=
# "train") are rejected within HELD_OUT_MARGIN of any of them in every dimension, so a
# policy never trains on a shelf within 2 cm of one it is evaluated on.
HELD_OUT_SIZES = (
    ShelfSizes(0.85, 0.55, 0.30),
    ShelfSizes(0.95, 0.70, 0.35),
    ShelfSizes(0.90, 0.62, 0.27),
    ShelfSizes(0.82, 0.72, 0.38),
)
HELD_OUT_MARGIN = 0.02
MAX_SIZE_DRAWS = 1000


# Objects start within this depth of a receptacle's open face: the Panda's horizontal
# reach ends about 0.88 m from its base, short of a 0.4 m deep rung's back.
REACHABLE_DEPTH = 0.25


def _front_band(rung: FixedBoxSpec) -> FixedBoxSpec:
    """The front ``REACHABLE_DEPTH`` of a rung (all of a rung no deeper than that)."""
    (cx, cy, cz), (hx, hy, hz) = rung.center, rung.half_extents
    depth = min(2 * hx, REACHABLE_DEPTH)
    front = cx - hx
    return FixedBoxSpec(rung.name, (front + depth / 2, cy, cz), (depth / 2, hy, hz), rung.rgba)


class ShelfReceptacleTask(ShelfPickTask):
    """ShelfPick-1 with the shelf's height, width and depth drawn per episode."""

    scene_parameter_names = ("shelf_height", "shelf_width", "shelf_depth")

    def __init__(self) -> None:
        super().__init__("1")
        self.name = "ShelfReceptacle"

    def shelf_for(self, parameters: np.ndarray) -> ShelfSpec:
        height, width, depth = (float(v) for v in parameters)
        return ShelfSpec(SHELF_FRONT_X, 0.0, TABLE_TOP_Z, height, width, depth)

    def scene_parameter_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        ranges = np.array([HEIGHT_RANGE, WIDTH_RANGE, DEPTH_RANGE])
        return ranges[:, 0].copy(), ranges[:, 1].copy()

    def sample_scene_parameters(self, rng: np.random.Generator, split: str) -> np.ndarray:
        if split == "eval":
            return HELD_OUT_SIZES[int(rng.integers(len(HELD_OUT_SIZES)))].as_array()
        low, high = self.scene_parameter_bounds()
        held_out = np.array([size.as_array() for size in HELD_OUT_SIZES])
        for _ in range(MAX_SIZE_DRAWS):
            draw = rng.uniform(low, high)
            if not np.any(np.all(np.abs(held_out - draw) <= HELD_OUT_MARGIN, axis=1)):
                return draw
        raise SceneSamplingError("No training shelf size outside the held-out margins.")

    def check_scene_parameters(self, parameters: np.ndarray) -> None:
        super().check_scene_parameters(parameters)
        low, high = self.scene_parameter_bounds()
        if np.any(parameters < low - 1e-9) or np.any(parameters > high + 1e-9):
            raise InvalidInputError(
                f"Shelf sizes {parameters.tolist()} lie outside {low.tolist()}..{high.tolist()}; "
                "the sim_state is corrupt or from another env id."
            )

    def surfaces_for(self, parameters: np.ndarray) -> tuple[FixedBoxSpec, ...]:
        return (TABLE, *self.shelf_for(parameters).rungs())

    def obstacles_for(self, parameters: np.ndarray) -> tuple[FixedBoxSpec, ...]:
        return self.shelf_for(parameters).walls()

    def sample_placements(
        self, rng: np.random.Generator, variant: int = 0, parameters: np.ndarray | None = None
    ) -> dict[str, ObjectPlacement]:
        if parameters is None:
            raise InvalidInputError("ShelfReceptacle places objects on a sized shelf.")
        spec = self.object_spec(variant)
        bottom = self.shelf_for(parameters).rungs()[0]
        x, y = uniform_on_rung(rng, _front_band(bottom), footprint_radius(spec))
        z = bottom.top_z + DROP_CLEARANCE
        return {OBJECT_SLOT: ObjectPlacement((x, y, z), float(rng.uniform(0, 2 * np.pi)))}
