"""Joint-space control: seven joint deltas, for the paper's joint versus task-space study."""

from __future__ import annotations

import numpy as np


class JointDeltaPositionController:
    """Action ``[dq1..dq7, gripper]`` in ``[-1, 1]``.

    Each unit of action is one control step at the joint's URDF velocity limit, so ``+1``
    asks for the fastest motion the real arm allows. As in task space, deltas apply to the
    previous joint target (kept within ``max_lead`` rad of the measured joints), and
    targets are clipped to the joint limits.
    """

    action_dim = 8

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        velocity_limits: np.ndarray,
        control_dt: float,
        max_lead: float = 0.2,
    ) -> None:
        self.lower = np.asarray(lower, float)
        self.upper = np.asarray(upper, float)
        self.max_step = np.asarray(velocity_limits, float) * control_dt
        self.max_lead = max_lead

    def reference_joints(self, q_measured: np.ndarray, q_reference: np.ndarray) -> np.ndarray:
        """The previous target, pulled to within ``max_lead`` of the measured joints."""
        return np.clip(q_reference, q_measured - self.max_lead, q_measured + self.max_lead)

    def arm_targets(
        self, q_measured: np.ndarray, q_reference: np.ndarray, action: np.ndarray
    ) -> np.ndarray:
        reference = self.reference_joints(q_measured, q_reference)
        return np.clip(reference + action[:7] * self.max_step, self.lower, self.upper)
