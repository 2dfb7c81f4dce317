"""The paper's binary gripper: a positive command closes, anything else opens.

The finger setpoint ramps over ``ramp_time`` rather than jumping, so the 70 N squeeze builds
up gently instead of slamming the fingers into the object.
"""

from __future__ import annotations

from optimus_envs.robot.panda import FINGER_CLOSED, FINGER_OPEN


def gripper_setpoint(command: float) -> float:
    return FINGER_CLOSED if command > 0.0 else FINGER_OPEN


class GripperRamp:
    """Moves the gripper actuator setpoint towards open or closed at a bounded rate."""

    def __init__(self, physics_dt: float, ramp_time: float = 0.3) -> None:
        self.max_change = (FINGER_OPEN - FINGER_CLOSED) * physics_dt / ramp_time

    def next_ctrl(self, current_ctrl: float, command: float) -> float:
        goal = gripper_setpoint(command)
        delta = max(-self.max_change, min(self.max_change, goal - current_ctrl))
        return current_ctrl + delta
