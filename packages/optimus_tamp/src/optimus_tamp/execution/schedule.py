"""Flatten a :class:`TampPlan` into one joint target and gripper command per control step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimus_envs.planning import closing_steps
from optimus_tamp.errors import InvalidInputError
from optimus_tamp.planner.results import SegmentKind, TampPlan


@dataclass(frozen=True)
class ScheduledStep:
    q: np.ndarray  # arm joint target at the end of this control step
    gripper_closed: bool
    segment: int  # index into plan.segments
    kind: SegmentKind


def schedule(plan: TampPlan, stall_steps: int) -> list[ScheduledStep]:
    """Per-step targets; grasps and releases hold still for ``stall_steps`` steps.

    A grasp holds still longer when the fingers need longer to close on the object (a
    5 mm mug rim takes 6 steps of the gripper's ramp, a 4 cm block 3), so the hand never
    lifts before it has a grip. Each trajectory's first sample is where the previous
    segment ended, so it is skipped.
    """
    if stall_steps < 1:
        raise InvalidInputError(f"stall_steps must be at least 1, got {stall_steps}.")
    steps: list[ScheduledStep] = []
    if not plan.segments:  # the goal already holds: nothing to do
        return steps
    last_q: np.ndarray | None = None
    # Every motion segment is sampled at the control period.
    control_dt = next(s.trajectory.dt for s in plan.segments if s.trajectory is not None)
    for index, segment in enumerate(plan.segments):
        if segment.trajectory is None:
            if last_q is None:
                raise InvalidInputError("A plan cannot start with a grasp or release.")
            count = stall_steps
            if segment.kind == SegmentKind.GRASP and segment.grasp_width is not None:
                count = max(count, closing_steps(segment.grasp_width, control_dt))
            steps += [
                ScheduledStep(last_q, segment.gripper_closed, index, segment.kind)
                for _ in range(count)
            ]
            continue
        for q in segment.trajectory.positions[1:]:
            steps.append(ScheduledStep(q, segment.gripper_closed, index, segment.kind))
        last_q = segment.trajectory.positions[-1]
    return steps
