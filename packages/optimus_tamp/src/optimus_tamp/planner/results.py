"""What :func:`optimus_tamp.solve` returns: a plan, or a failure with its reason."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from optimus_tamp.geometry.timing import JointTrajectory


class SegmentKind(StrEnum):
    FREE_MOTION = "free_motion"
    HOLDING_MOTION = "holding_motion"
    APPROACH = "approach"
    RETREAT = "retreat"
    GRASP = "grasp"
    RELEASE = "release"


@dataclass(frozen=True)
class PlanSegment:
    """One piece of the executed plan.

    Motion segments carry a joint trajectory; ``GRASP``/``RELEASE`` carry none (the expert
    stalls with the gripper closing or opening). ``gripper_closed`` is the gripper command
    during the segment and ``held_object`` what the hand carries. A ``GRASP`` segment's
    ``grasp_width`` is the width the fingers close on, which sets how long closing takes,
    and ``grasp_pose`` the planned TCP pose in the object's frame.
    """

    kind: SegmentKind
    trajectory: JointTrajectory | None
    gripper_closed: bool
    held_object: str | None
    action: str  # the symbolic action this segment implements
    grasp_width: float | None = None
    grasp_pose: np.ndarray | None = None

    @property
    def end_q(self) -> np.ndarray | None:
        return None if self.trajectory is None else self.trajectory.positions[-1]


@dataclass(frozen=True)
class PlanStats:
    plan_time_s: float
    iterations: int
    bindings_tried: int
    search_expansions: int
    cost_history: tuple[float, ...]


@dataclass(frozen=True)
class TampPlan:
    """A bound, time-parameterised plan."""

    skeleton: tuple[str, ...]
    segments: tuple[PlanSegment, ...]
    cost: float  # joint path length (infinity norm, rad) plus one per pick or place
    stats: PlanStats

    def joint_positions(self) -> np.ndarray:
        """All motion segments' positions, end to end."""
        parts = [s.trajectory.positions for s in self.segments if s.trajectory is not None]
        return np.vstack(parts)


class FailureReason(StrEnum):
    """Why the solver returned no plan; ``optimus-datagen`` and the benchmarks count these."""

    INVALID_PROBLEM = "invalid_problem"  # the goal or scene cannot be expressed
    NO_SKELETON = "no_skeleton"  # no symbolic plan exists (with the streams still enabled)
    BINDING_FAILED = "binding_failed"  # skeletons found, but no geometry worked in time
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class PlanFailure:
    """No plan within the budget: the reason, a message for people, and what was tried.

    ``binding_failures`` counts the failures of each stream instance (its key joined with
    ``/``), which says which geometry held the solver back.
    """

    reason: FailureReason
    message: str
    stats: PlanStats
    binding_failures: dict[str, int] = field(default_factory=dict)


PlanResult = TampPlan | PlanFailure
"""What a solve returns: a plan to execute, or the failure and its reason."""
