"""Spread each control step's joint target over the physics substeps.

Jumping the position-servo setpoint once per 50 ms control step makes the servo lag build
up (71 mm in our probe), and a velocity feed-forward that jumps between steps makes the
12 Nm wrist chatter. Instead each step follows a cubic Hermite segment from the previous
step's end (position and velocity) to the new target, arriving with the step's average
velocity. Position and velocity references are therefore consistent within a step and
continuous across steps, and the servo tracks them within a few milliradians. The
position actuators apply ``kp (q_ref - q) + kv (qd_ref - qd)`` when fed
``ctrl = q_ref + (kv / kp) qd_ref``.
"""

from __future__ import annotations

import numpy as np


class JointTargetInterpolator:
    """Per-substep servo setpoints between consecutive control-step joint targets.

    Its state (the last target and its arrival velocity) is part of the env's simulator
    state, so an exact restore reproduces the same setpoints.
    """

    def __init__(self, num_joints: int, num_substeps: int, control_dt: float, kv_over_kp: float):
        self.num_joints = num_joints
        self.num_substeps = num_substeps
        self.control_dt = control_dt
        self.kv_over_kp = kv_over_kp
        self._start = np.zeros(num_joints)
        self._goal = np.zeros(num_joints)
        self._start_velocity = np.zeros(num_joints)
        self._goal_velocity = np.zeros(num_joints)

    @property
    def state_size(self) -> int:
        return 2 * self.num_joints

    def reset(self, q: np.ndarray) -> None:
        """Hold still at ``q``."""
        self.set_state(np.concatenate([q, np.zeros(self.num_joints)]))

    def begin_step(self, target: np.ndarray) -> None:
        """Start a control step towards ``target``."""
        self._start[:] = self._goal
        self._start_velocity[:] = self._goal_velocity
        self._goal[:] = target
        self._goal_velocity[:] = (self._goal - self._start) / self.control_dt

    def reference(self, substep: int) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity references at substep ``substep`` in ``[1, num_substeps]``."""
        s = substep / self.num_substeps
        duration = self.control_dt
        q0, q1 = self._start, self._goal
        m0, m1 = self._start_velocity * duration, self._goal_velocity * duration
        position = (
            (2 * s**3 - 3 * s**2 + 1) * q0
            + (s**3 - 2 * s**2 + s) * m0
            + (-2 * s**3 + 3 * s**2) * q1
            + (s**3 - s**2) * m1
        )
        velocity = (
            (6 * s**2 - 6 * s) * q0
            + (3 * s**2 - 4 * s + 1) * m0
            + (-6 * s**2 + 6 * s) * q1
            + (3 * s**2 - 2 * s) * m1
        ) / duration
        return position, velocity

    def ctrl(self, substep: int) -> np.ndarray:
        """Position-actuator command for substep ``substep`` in ``[1, num_substeps]``."""
        position, velocity = self.reference(substep)
        return position + self.kv_over_kp * velocity

    @property
    def target(self) -> np.ndarray:
        return self._goal.copy()

    def get_state(self) -> np.ndarray:
        return np.concatenate([self._goal, self._goal_velocity])

    def set_state(self, state: np.ndarray) -> None:
        self._goal[:] = state[: self.num_joints]
        self._goal_velocity[:] = state[self.num_joints :]
        self._start[:] = self._goal
        self._start_velocity[:] = self._goal_velocity
