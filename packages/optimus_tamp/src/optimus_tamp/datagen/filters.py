"""The paper's demonstration filters (section "Filtering Demonstrations").

1. **Workspace**: drop episodes whose end effector leaves a bounding box of the visible
   workspace. Decided per episode.
2. **Path length**: drop task-space path-length outliers, longer than the mean plus two
   standard deviations of all successful demonstrations. Decided over the population.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimus_tamp.errors import InvalidInputError


@dataclass(frozen=True)
class WorkspaceBox:
    """Axis-aligned bounds (m, world frame) the TCP must stay inside."""

    low: tuple[float, float, float]
    high: tuple[float, float, float]

    def contains(self, tcp_positions: np.ndarray) -> bool:
        points = np.asarray(tcp_positions).reshape(-1, 3)
        return bool(np.all(points >= self.low) and np.all(points <= self.high))


# The table area the front camera sees, from the table top to 0.6 m above it.
DEFAULT_WORKSPACE = WorkspaceBox(low=(0.15, -0.45, 0.78), high=(0.85, 0.45, 1.4))


def tcp_path_length(tcp_positions: np.ndarray) -> float:
    """Task-space path length (m) of a TCP trajectory."""
    points = np.asarray(tcp_positions).reshape(-1, 3)
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


@dataclass(frozen=True)
class PathLengthFilter:
    """Keeps lengths at most ``mean + sigmas * std`` of the population it was fit on."""

    mean: float
    std: float
    sigmas: float = 2.0

    @property
    def threshold(self) -> float:
        return self.mean + self.sigmas * self.std

    @classmethod
    def fit(cls, lengths: list[float] | np.ndarray, sigmas: float = 2.0) -> PathLengthFilter:
        values = np.asarray(lengths, dtype=float)
        if values.size == 0:
            raise InvalidInputError("Cannot fit the path-length filter on no demonstrations.")
        return cls(float(values.mean()), float(values.std()), sigmas)

    def keeps(self, length: float) -> bool:
        return length <= self.threshold
