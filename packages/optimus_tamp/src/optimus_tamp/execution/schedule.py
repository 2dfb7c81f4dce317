"""Flatten a :class:`TampPlan` into one joint target and gripper command per control step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimus_tamp.planner.results import SegmentKind, TampPlan


@dataclass(frozen=True)
class ScheduledStep:
    q: np.ndarray  # arm joint target at the end of this control step
    gripper_closed: bool
    segment: int  # index into plan.segments
    kind: SegmentKind


def schedule(plan: TampPlan, stall_steps: int) -> list[ScheduledStep]:
    """Per-step targets; grasps and releases hold still for ``stall_steps`` steps.

    Each trajectory's first sample is where the previous segment ended, so it is skipped.
    """
    if stall_steps < 1:
        raise ValueError(f"stall_steps must be at least 1, got {stall_steps}.")
    steps: list[ScheduledStep] = []
    last_q: np.ndarray | None = None
    for index, segment in enumerate(plan.segments):
        if segment.trajectory is None:
            if last_q is None:
                raise ValueError("A plan cannot start with a grasp or release.")
            steps += [
                ScheduledStep(last_q, segment.gripper_closed, index, segment.kind)
                for _ in range(stall_steps)
            ]
            continue
        for q in segment.trajectory.positions[1:]:
            steps.append(ScheduledStep(q, segment.gripper_closed, index, segment.kind))
        last_q = segment.trajectory.positions[-1]
    return steps
