"""The paper's binary gripper: a positive command closes, anything else opens.

The finger setpoint ramps over ``ramp_time`` rather than jumping, so the 70 N squeeze builds
up gently instead of slamming the fingers into the object. Closing drives the setpoint past
the fingers' stop to :data:`~optimus_envs.robot.panda.GRIPPER_SQUEEZE_SETPOINT`, so the
squeeze is the force limit whatever the object's width; opening starts from the stop, so
releasing takes no longer than it would without the overshoot.
"""

from __future__ import annotations

import math

from optimus_envs.robot.panda import FINGER_CLOSED, FINGER_OPEN, GRIPPER_SQUEEZE_SETPOINT

RAMP_TIME = 0.3  # s from fully open to the closed stop


def gripper_setpoint(command: float) -> float:
    return GRIPPER_SQUEEZE_SETPOINT if command > 0.0 else FINGER_OPEN


class GripperRamp:
    """Moves the gripper actuator setpoint towards open or closed at a bounded rate."""

    def __init__(self, physics_dt: float, ramp_time: float = RAMP_TIME) -> None:
        self.max_change = (FINGER_OPEN - FINGER_CLOSED) * physics_dt / ramp_time

    def next_ctrl(self, current_ctrl: float, command: float) -> float:
        goal = gripper_setpoint(command)
        if goal > current_ctrl:
            current_ctrl = max(current_ctrl, FINGER_CLOSED)
        delta = max(-self.max_change, min(self.max_change, goal - current_ctrl))
        return current_ctrl + delta


def closing_time(width: float, ramp_time: float = RAMP_TIME) -> float:
    """Seconds from open until the ramped setpoint reaches an object ``width`` wide (m)."""
    travel = min(max(FINGER_OPEN - width / 2, 0.0), FINGER_OPEN - FINGER_CLOSED)
    return travel / (FINGER_OPEN - FINGER_CLOSED) * ramp_time


def closing_steps(width: float, control_dt: float, settle_steps: int = 2) -> int:
    """Control steps to close on an object ``width`` wide and build up the squeeze."""
    return math.ceil(closing_time(width) / control_dt - 1e-9) + settle_steps
