"""Time-parameterise joint paths under velocity and acceleration limits with toppra.

Paths are first shortcut (random pairs of points joined when the straight segment is
collision-free, the paper's smoothing step) and densified, so toppra's cubic spline stays
close to the checked polyline. toppra enforces the limits at its grid points only, and
the spline can still leave the polyline, so the sampled trajectory is checked again.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

# toppra 0.6's docstrings hold backslashes that Python 3.12 warns about when it first
# compiles them: eight SyntaxWarnings on a user's first run, about code not ours.
with warnings.catch_warnings():
    warnings.filterwarnings("ignore", category=SyntaxWarning)
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

from optimus_tamp.errors import TimingError
from optimus_tamp.geometry.collision import DENSE_RESOLUTION, CollisionChecker

# Franka's documented joint acceleration limits (rad/s^2).
PANDA_ACCELERATION_LIMITS = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])

ta.setup_logging("WARNING")


@dataclass(frozen=True)
class TimingConfig:
    velocity_scale: float = 0.5
    acceleration_scale: float = 0.25
    densify_step: float = 0.05  # rad between spline knots
    shortcut_iterations: int = 40
    check_resolution: float = DENSE_RESOLUTION


@dataclass(frozen=True)
class JointTrajectory:
    """Positions sampled at a fixed period ``dt``, from rest to rest."""

    positions: np.ndarray  # (T, dof)
    dt: float

    @property
    def duration(self) -> float:
        return (len(self.positions) - 1) * self.dt

    def path_length(self) -> float:
        """Sum of infinity-norm joint steps, the plan-cost measure."""
        return float(np.abs(np.diff(self.positions, axis=0)).max(axis=1).sum())


def shortcut(
    path: list[np.ndarray],
    checker: CollisionChecker,
    rng: np.random.Generator,
    iterations: int,
    resolution: float = DENSE_RESOLUTION,
) -> list[np.ndarray]:
    path = [p.copy() for p in path]
    # A short path offers few pairs, and the random draws repeat them: each distinct
    # segment is checked once (a dense check of a long segment is a thousand collision
    # queries), which returns the same path, faster.
    verdicts: dict[tuple[bytes, bytes], bool] = {}
    for _ in range(iterations):
        if len(path) <= 2:
            break
        i, j = sorted(rng.choice(len(path), size=2, replace=False))
        if j - i < 2:
            continue
        key = (path[i].tobytes(), path[j].tobytes())
        if key not in verdicts:
            verdicts[key] = checker.segment_valid(path[i], path[j], resolution)
        if verdicts[key]:
            path = path[: i + 1] + path[j:]
    return path


def _densify(path: list[np.ndarray], step: float) -> np.ndarray:
    points = [path[0]]
    for a, b in pairwise(path):
        count = max(1, int(np.ceil(np.abs(b - a).max() / step)))
        points.extend(a + (b - a) * (k / count) for k in range(1, count + 1))
    return np.array(points)


def retime(
    path: list[np.ndarray],
    velocity_limits: np.ndarray,
    dt: float,
    config: TimingConfig | None = None,
) -> JointTrajectory:
    """A rest-to-rest trajectory along ``path`` sampled every ``dt`` seconds."""
    config = config or TimingConfig()
    points = _densify(path, config.densify_step)
    if len(points) < 2 or (np.abs(points[-1] - points[0]).max() < 1e-9 and len(points) <= 2):
        return JointTrajectory(np.array([points[0], points[-1]]), dt)
    steps = np.abs(np.diff(points, axis=0)).max(axis=1)
    keep = np.concatenate([[True], steps > 1e-9])
    points = points[keep]
    if len(points) < 2:
        return JointTrajectory(np.array([path[0], path[-1]]), dt)
    knots = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    knots /= knots[-1]
    spline = ta.SplineInterpolator(knots, points)
    velocity = velocity_limits * config.velocity_scale
    acceleration = PANDA_ACCELERATION_LIMITS[: len(velocity)] * config.acceleration_scale
    instance = algo.TOPPRA(
        [
            constraint.JointVelocityConstraint(np.column_stack([-velocity, velocity])),
            constraint.JointAccelerationConstraint(np.column_stack([-acceleration, acceleration])),
        ],
        spline,
        parametrizer="ParametrizeConstAccel",
    )
    trajectory = instance.compute_trajectory()
    if trajectory is None:
        raise TimingError("toppra could not parameterise the path.")
    times = np.arange(0.0, trajectory.duration, dt)
    samples = np.vstack([trajectory(times), points[-1]])
    return JointTrajectory(samples, dt)


def smooth_and_retime(
    path: list[np.ndarray],
    checker: CollisionChecker,
    velocity_limits: np.ndarray,
    dt: float,
    rng: np.random.Generator,
    config: TimingConfig | None = None,
) -> JointTrajectory | None:
    """Shortcut, retime and re-check ``path``; falls back to the unshortcut path, else None."""
    config = config or TimingConfig()
    shortened = shortcut(path, checker, rng, config.shortcut_iterations, config.check_resolution)
    for candidate in (shortened, path):
        trajectory = retime(candidate, velocity_limits, dt, config)
        if checker.path_valid(list(trajectory.positions), config.check_resolution):
            return trajectory
    return None
