"""The Stack family (paper appendix "Environments"): stack blocks in a fixed order.

The base block ``cube_0`` has a 2.5 cm half-extent and every other block 2 cm, as in
robosuite's Stack, which the paper extended to five blocks and a 28 x 28 cm area.
"""

from __future__ import annotations

import itertools

import numpy as np

from optimus_envs.errors import InvalidInputError
from optimus_envs.scene.elements import BoxObjectSpec, FixedBoxSpec
from optimus_envs.scene.layout import TABLE, TABLE_TOP_Z, WORKSPACE_CENTER
from optimus_envs.tasks.base import ObjectPlacement, Task, sample_separated_positions
from optimus_envs.world_state import Fact

BASE_HALF_EXTENT = 0.025
BLOCK_HALF_EXTENT = 0.02
# Solid wood-like blocks: 1000 kg/m^3 (robosuite's cube density).
BLOCK_DENSITY = 1000.0
STACK_AREA_SIZE = 0.28
MAX_BLOCKS = 5

BLOCK_COLOURS: tuple[tuple[str, tuple[float, float, float, float]], ...] = (
    ("red", (0.85, 0.15, 0.12, 1.0)),
    ("green", (0.15, 0.7, 0.2, 1.0)),
    ("blue", (0.15, 0.3, 0.85, 1.0)),
    ("yellow", (0.92, 0.8, 0.12, 1.0)),
    ("purple", (0.6, 0.2, 0.75, 1.0)),
)


def make_blocks(num_blocks: int) -> tuple[BoxObjectSpec, ...]:
    if not 2 <= num_blocks <= MAX_BLOCKS:
        raise InvalidInputError(f"num_blocks must be in [2, {MAX_BLOCKS}], got {num_blocks}.")
    blocks = []
    for i in range(num_blocks):
        h = BASE_HALF_EXTENT if i == 0 else BLOCK_HALF_EXTENT
        blocks.append(
            BoxObjectSpec(
                name=f"cube_{i}",
                half_extents=(h, h, h),
                rgba=BLOCK_COLOURS[i][1],
                mass=BLOCK_DENSITY * (2 * h) ** 3,
            )
        )
    return tuple(blocks)


def _footprint_radius(block: BoxObjectSpec) -> float:
    return float(np.hypot(block.half_extents[0], block.half_extents[1]))


def _stack_goal(blocks: tuple[BoxObjectSpec, ...]) -> list[Fact]:
    return [("On", upper.name, lower.name) for lower, upper in itertools.pairwise(blocks)]


def _order_phrase(num_blocks: int) -> str:
    return ", ".join(colour for colour, _ in BLOCK_COLOURS[:num_blocks])


class StackTask(Task):
    """Stack ``num_blocks`` blocks in colour order on the table."""

    default_cameras = ("front", "wrist")

    def __init__(self, num_blocks: int = 2) -> None:
        self.num_blocks = num_blocks
        self._blocks = make_blocks(num_blocks)
        self.name = {2: "Stack", 3: "StackThree", 4: "StackFour", 5: "StackFive"}[num_blocks]

    @property
    def objects(self) -> tuple[BoxObjectSpec, ...]:
        return self._blocks

    @property
    def surfaces(self) -> tuple[FixedBoxSpec, ...]:
        return (TABLE,)

    def goal(self) -> tuple[Fact, ...]:
        return tuple(_stack_goal(self._blocks))

    @property
    def instruction(self) -> str:
        return f"stack the blocks bottom to top: {_order_phrase(self.num_blocks)}"

    def sample_placements(
        self, rng: np.random.Generator, variant: int = 0, parameters: np.ndarray | None = None
    ) -> dict[str, ObjectPlacement]:
        cx, cy, _ = WORKSPACE_CENTER
        half = STACK_AREA_SIZE / 2
        region = (cx - half, cx + half, cy - half, cy + half)
        radii = [_footprint_radius(b) for b in self._blocks]
        xy = sample_separated_positions(rng, radii, [region] * len(radii))
        return {
            block.name: ObjectPlacement(
                (x, y, TABLE_TOP_Z + block.half_extents[2]), float(rng.uniform(0, 2 * np.pi))
            )
            for block, (x, y) in zip(self._blocks, xy, strict=True)
        }


PLATFORM_HALF_EXTENTS = (0.1, 0.1, 0.015)
PLATFORM_Y_OFFSET = 0.18
# Keep blocks this far inside a platform's edge so they start fully supported.
_PLATFORM_MARGIN = 0.03

TARGET_PLATFORM = FixedBoxSpec(
    name="platform_target",
    center=(WORKSPACE_CENTER[0], -PLATFORM_Y_OFFSET, TABLE_TOP_Z + PLATFORM_HALF_EXTENTS[2]),
    half_extents=PLATFORM_HALF_EXTENTS,
    rgba=(0.3, 0.75, 0.75, 1.0),
)
OTHER_PLATFORM = FixedBoxSpec(
    name="platform_other",
    center=(WORKSPACE_CENTER[0], PLATFORM_Y_OFFSET, TABLE_TOP_Z + PLATFORM_HALF_EXTENTS[2]),
    half_extents=PLATFORM_HALF_EXTENTS,
    rgba=(0.55, 0.55, 0.58, 1.0),
)


class StackAdaptTask(Task):
    """Stack on the target (teal) platform; half the time the base block starts elsewhere.

    With probability 0.5 the base block starts on the other (grey) platform, so the plan
    must first carry it over. Every other block starts on a platform chosen uniformly.
    """

    name = "StackAdapt"
    default_cameras = ("front", "wrist")

    def __init__(self, num_blocks: int = 2) -> None:
        self.num_blocks = num_blocks
        self._blocks = make_blocks(num_blocks)

    @property
    def objects(self) -> tuple[BoxObjectSpec, ...]:
        return self._blocks

    @property
    def surfaces(self) -> tuple[FixedBoxSpec, ...]:
        return (TABLE, TARGET_PLATFORM, OTHER_PLATFORM)

    def goal(self) -> tuple[Fact, ...]:
        return (("On", self._blocks[0].name, TARGET_PLATFORM.name), *_stack_goal(self._blocks))

    @property
    def instruction(self) -> str:
        return (
            "stack the blocks on the teal platform, bottom to top: "
            f"{_order_phrase(self.num_blocks)}"
        )

    @staticmethod
    def _region(platform: FixedBoxSpec, radius: float) -> tuple[float, float, float, float]:
        (cx, cy, _), (hx, hy, _) = platform.center, platform.half_extents
        inset = max(radius, _PLATFORM_MARGIN)
        return (cx - hx + inset, cx + hx - inset, cy - hy + inset, cy + hy - inset)

    def sample_placements(
        self, rng: np.random.Generator, variant: int = 0, parameters: np.ndarray | None = None
    ) -> dict[str, ObjectPlacement]:
        base_on_target = bool(rng.random() < 0.5)
        platforms = [TARGET_PLATFORM if base_on_target else OTHER_PLATFORM]
        for _ in self._blocks[1:]:
            platforms.append(TARGET_PLATFORM if rng.random() < 0.5 else OTHER_PLATFORM)
        radii = [_footprint_radius(b) for b in self._blocks]
        regions = [self._region(p, r) for p, r in zip(platforms, radii, strict=True)]
        xy = sample_separated_positions(rng, radii, regions)
        return {
            block.name: ObjectPlacement(
                (x, y, platform.top_z + block.half_extents[2]), float(rng.uniform(0, 2 * np.pi))
            )
            for block, platform, (x, y) in zip(self._blocks, platforms, xy, strict=True)
        }
