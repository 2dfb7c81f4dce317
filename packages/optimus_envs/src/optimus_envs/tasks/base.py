"""The interface every task implements; the env turns a task into a Gymnasium environment."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from optimus_envs.errors import InvalidInputError, SceneSamplingError
from optimus_envs.scene.elements import FixedBoxSpec, ObjectSpec
from optimus_envs.world_state import Fact


@dataclass(frozen=True)
class ObjectPlacement:
    """Where an object starts: its centre position and a yaw about world z (rad)."""

    position: tuple[float, float, float]
    yaw: float

    def quaternion(self) -> np.ndarray:
        return np.array([np.cos(self.yaw / 2), 0.0, 0.0, np.sin(self.yaw / 2)])


class Task(ABC):
    """A manipulation task: its scene content, initial-state distribution and goal.

    Success is never coded per task: the env checks the goal facts physically with
    :func:`optimus_envs.tasks.predicates.goal_reached`, so the TAMP expert can solve any task
    from :meth:`goal` alone.

    A task may have several *variants*: the same slots filled with different objects (the
    multi-object PickPlace-19 and -72 draw one library object per episode). The env builds
    one MuJoCo model per variant; slots, goal and observation layout never change.
    """

    #: Short task name, used in ``WorldState.task`` and dataset metadata.
    name: str
    #: Camera names observed by default (the paper's choice for this task).
    default_cameras: tuple[str, ...]
    #: Whether the oracle carries each object's shelf grasps (horizontal approaches,
    #: validated under a rung), which cost a validation build per object.
    uses_shelf_grasps: bool = False

    @property
    @abstractmethod
    def objects(self) -> tuple[ObjectSpec, ...]:
        """Movable objects of variant 0, in the fixed order of ``environment_state``."""

    @property
    @abstractmethod
    def surfaces(self) -> tuple[FixedBoxSpec, ...]:
        """Static support surfaces (the table first)."""

    @property
    def obstacles(self) -> tuple[FixedBoxSpec, ...]:
        """Static boxes that are not supports (bin walls); none by default."""
        return ()

    #: Names of the per-episode scene parameters (a receptacle's sizes) in the order
    #: ``get_sim_state()`` and ``environment_state`` carry them; empty for a fixed scene.
    scene_parameter_names: tuple[str, ...] = ()
    #: The splits :meth:`sample_scene_parameters` draws from: "train" for data
    #: generation, "eval" for a held-out set (the ``receptacle_split`` option).
    scene_parameter_splits: tuple[str, ...] = ("train", "eval")

    @property
    def num_variants(self) -> int:
        return 1

    def sample_scene_parameters(self, rng: np.random.Generator, split: str) -> np.ndarray:
        """The scene parameters of a new episode, drawn after the variant; a fixed scene
        has none and draws nothing from ``rng``."""
        return np.zeros(0)

    def check_scene_parameters(self, parameters: np.ndarray) -> None:
        """Raise unless ``parameters`` could have been drawn (a restored state's)."""
        if len(parameters) != len(self.scene_parameter_names):
            raise InvalidInputError(
                f"{self.name} has {len(self.scene_parameter_names)} scene parameters, got "
                f"{len(parameters)}."
            )

    def scene_parameter_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of every scene parameter (for the observation space)."""
        return np.zeros(0), np.zeros(0)

    def surfaces_for(self, parameters: np.ndarray) -> tuple[FixedBoxSpec, ...]:
        """The support surfaces of a scene with ``parameters`` (:attr:`surfaces` if fixed)."""
        return self.surfaces

    def obstacles_for(self, parameters: np.ndarray) -> tuple[FixedBoxSpec, ...]:
        """The obstacles of a scene with ``parameters`` (:attr:`obstacles` if fixed)."""
        return self.obstacles

    def objects_for(self, variant: int) -> tuple[ObjectSpec, ...]:
        """The movable objects of ``variant`` (same names and order for every variant)."""
        self._check_variant(variant)
        return self.objects

    def sample_variant(self, rng: np.random.Generator) -> int:
        """The variant of a new episode; drawn before :meth:`sample_placements`."""
        return 0 if self.num_variants == 1 else int(rng.integers(self.num_variants))

    def _check_variant(self, variant: int) -> None:
        if not 0 <= variant < self.num_variants:
            raise InvalidInputError(
                f"{self.name} has variants 0..{self.num_variants - 1}; got {variant}."
            )

    @abstractmethod
    def goal(self) -> tuple[Fact, ...]:
        """The symbolic goal, e.g. ``(("On", "cube_1", "cube_0"),)``."""

    @abstractmethod
    def sample_placements(
        self, rng: np.random.Generator, variant: int = 0, parameters: np.ndarray | None = None
    ) -> dict[str, ObjectPlacement]:
        """Initial object placements for one episode of ``variant`` (and, for a task with
        scene parameters, of ``parameters``), drawn from ``rng`` only."""

    @property
    @abstractmethod
    def instruction(self) -> str:
        """A natural-language task string (stored with every dataset frame)."""


def sample_separated_positions(
    rng: np.random.Generator,
    radii: list[float],
    regions: list[tuple[float, float, float, float]],
    clearance: float = 0.01,
    max_tries: int = 10_000,
) -> list[tuple[float, float]]:
    """Uniform xy positions, one per radius, each in its region ``(x0, x1, y0, y1)``.

    Footprints (discs of the given radii plus ``clearance``) never overlap. Rejection
    sampling restarts the whole set, so the result is exactly uniform over valid layouts.
    """
    for _ in range(max_tries):
        points: list[tuple[float, float]] = []
        for radius, (x0, x1, y0, y1) in zip(radii, regions, strict=True):
            x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
            if all(
                np.hypot(x - px, y - py) >= radius + pr + clearance
                for (px, py), pr in zip(points, radii, strict=False)
            ):
                points.append((float(x), float(y)))
            else:
                break
        if len(points) == len(radii):
            return points
    raise SceneSamplingError(
        f"Could not place {len(radii)} objects without overlap in {max_tries} tries; "
        "the sampling regions are too small for these objects."
    )
