"""One evaluation episode: the job (a held-out problem and a seed) and what it did.

Plain data without simulator imports, so that reports, selection and tests build and read
them without ``optimus-envs``; :mod:`optimus_policy.sim` runs the jobs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class RolloutJob:
    """One episode: a held-out problem's initial state, rolled out with one seed."""

    episode_index: int
    seed: int
    sim_state: np.ndarray
    record_video: bool


@dataclass
class EpisodeResult:
    """What one episode of an agent (a policy or a baseline) did."""

    episode_index: int
    seed: int
    success: bool
    steps: int
    action_latencies_s: list[float] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)
    # None on success; e.g. "never grasped cube_1" (optimus_envs.outcome.OutcomeTracker).
    failure: str | None = None
    # Actions whose gripper command (the last dimension, > 0 closes) differs from the one
    # before; the gripper starts open (optimus_envs.episode.GripperChanges).
    gripper_changes: int = 0
    # Of those, the opens while the fingers pinched an object that was not over its goal
    # support (OutcomeTracker.holds_away_from_support): each is a let-go short of the goal.
    opens_away_from_support: int = 0
