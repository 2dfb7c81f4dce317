"""Non-overlapping initial layouts of objects by their oriented footprint rectangles.

A disc around a cereal box (17 x 5 cm) is 17 cm wide, so disc-based rejection sampling
cannot put four grocery items in one bin. Here each object occupies the rectangle of its
horizontal bounding box, turned by its yaw, and two rectangles overlap unless an axis of
one of them separates them (the separating-axis theorem).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimus_envs.errors import SceneSamplingError

Region = tuple[float, float, float, float]  # x0, x1, y0, y1


@dataclass(frozen=True)
class Footprint:
    """A rectangle: centre, yaw and half-sizes along its own axes (m)."""

    x: float
    y: float
    yaw: float
    half_x: float
    half_y: float

    def axes(self) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.array([[c, s], [-s, c]])

    def corners(self) -> np.ndarray:
        u, v = self.axes()
        centre = np.array([self.x, self.y])
        return np.array(
            [centre + a * self.half_x * u + b * self.half_y * v for a in (-1, 1) for b in (-1, 1)]
        )


def overlap(a: Footprint, b: Footprint, clearance: float = 0.0) -> bool:
    """Whether two rectangles, each grown by ``clearance / 2``, intersect."""
    corners_a, corners_b = a.corners(), b.corners()
    for axis in (*a.axes(), *b.axes()):
        pa, pb = corners_a @ axis, corners_b @ axis
        if pa.max() + clearance <= pb.min() or pb.max() + clearance <= pa.min():
            return False
    return True


def sample_footprints(
    rng: np.random.Generator,
    half_sizes: list[tuple[float, float]],
    regions: list[Region],
    clearance: float = 0.01,
    margin: float = 0.005,
    max_tries: int = 20_000,
) -> list[Footprint]:
    """Object ``i`` inside ``regions[i]`` at a uniform yaw, then a uniform position among
    those that keep its turned rectangle ``margin`` inside the region; none overlapping.

    Overlaps restart the whole layout. Along an axis where the turned rectangle is larger
    than its region (a basket on a small platform) it is centred, and overhangs.
    """
    for _ in range(max_tries):
        placed: list[Footprint] = []
        for (half_x, half_y), (x0, x1, y0, y1) in zip(half_sizes, regions, strict=True):
            yaw = float(rng.uniform(0, 2 * np.pi))
            c, s = abs(np.cos(yaw)), abs(np.sin(yaw))
            reach_x, reach_y = c * half_x + s * half_y + margin, s * half_x + c * half_y + margin
            x = _uniform_within(rng, x0 + reach_x, x1 - reach_x)
            y = _uniform_within(rng, y0 + reach_y, y1 - reach_y)
            candidate = Footprint(x, y, yaw, half_x, half_y)
            if any(overlap(candidate, other, clearance) for other in placed):
                break
            placed.append(candidate)
        if len(placed) == len(half_sizes):
            return placed
    raise SceneSamplingError(
        f"Could not lay out {len(half_sizes)} objects without overlap in {max_tries} tries; "
        "the regions are too small for these objects."
    )


def _uniform_within(rng: np.random.Generator, low: float, high: float) -> float:
    """Uniform in [low, high]; the midpoint when the interval is empty."""
    return float(rng.uniform(low, high)) if high > low else (low + high) / 2
