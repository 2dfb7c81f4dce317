"""Task-space delta-pose control (the paper's default) through mink differential IK.

Action ``[dx, dy, dz, drx, dry, drz, gripper]`` in ``[-1, 1]``. The translation (world
frame) scales to at most ``max_translation`` per step and the rotation, an axis-angle vector
in the world frame applied on the left of the current orientation, to at most
``max_rotation``.

Deltas are applied to the *reference* pose, the pose of the previous step's joint target,
rather than to the measured pose. Full-scale actions (1 m/s) ask for more acceleration
than the arm's torque limits allow, so the measured pose lags; re-anchoring every step on
the measured pose would turn that lag into drift (2.7 cm of sag after one fast step in our
probe). Anchoring on the reference makes every commanded delta land once the servo
catches up. So that a blocked arm (pressing on the table) cannot wind the reference up
without bound, it is pulled back to within ``max_lead`` metres and ``max_rotation_lead``
radians of the measured pose before the delta is applied.

Each step solves a few differential-IK iterations seeded at the reference joints: a frame
task on the TCP, a light posture task towards the home pose (which resolves the Panda's
redundancy consistently), and joint-limit constraints.
"""

from __future__ import annotations

import mink
import mujoco
import numpy as np

from optimus_envs.robot import panda


class EEDeltaPoseController:
    """Maps delta-pose actions to arm joint targets."""

    action_dim = 7

    def __init__(
        self,
        ik_model: mujoco.MjModel,
        home_q: np.ndarray,
        control_dt: float,
        max_translation: float = 0.05,
        max_rotation: float = 0.5,
        max_lead: float = 0.04,
        max_rotation_lead: float = 0.5,
        ik_iterations: int = 3,
        posture_cost: float = 1e-3,
    ) -> None:
        self.max_translation = max_translation
        self.max_rotation = max_rotation
        self.max_lead = max_lead
        self.max_rotation_lead = max_rotation_lead
        self.ik_iterations = ik_iterations
        self.control_dt = control_dt
        self._configuration = mink.Configuration(ik_model)
        self._arm_qpos = np.array(
            [ik_model.joint(name).qposadr[0] for name in panda.ARM_JOINT_NAMES]
        )
        self._frame_task = mink.FrameTask(
            frame_name=panda.TCP_BODY,
            frame_type="body",
            position_cost=1.0,
            orientation_cost=1.0,
        )
        posture = mink.PostureTask(ik_model, cost=posture_cost)
        home = ik_model.qpos0.copy()
        home[self._arm_qpos] = home_q
        posture.set_target(home)
        self._tasks = [self._frame_task, posture]
        self._limits = [mink.ConfigurationLimit(ik_model)]
        self._q = ik_model.qpos0.copy()

    def _tcp_pose(self, q_arm: np.ndarray) -> mink.SE3:
        self._q[self._arm_qpos] = q_arm
        self._configuration.update(self._q)
        return self._configuration.get_transform_frame_to_world(panda.TCP_BODY, "body")

    def reference_pose(self, q_measured: np.ndarray, q_reference: np.ndarray) -> mink.SE3:
        """The reference TCP pose, pulled back to within the allowed lead of the measured one."""
        measured = self._tcp_pose(q_measured)
        reference = self._tcp_pose(q_reference)
        offset = reference.translation() - measured.translation()
        distance = float(np.linalg.norm(offset))
        if distance > self.max_lead:
            offset *= self.max_lead / distance
        turn = (reference.rotation() @ measured.rotation().inverse()).log()
        angle = float(np.linalg.norm(turn))
        if angle > self.max_rotation_lead:
            turn *= self.max_rotation_lead / angle
        return mink.SE3.from_rotation_and_translation(
            mink.SO3.exp(turn) @ measured.rotation(), measured.translation() + offset
        )

    def target_pose(
        self, q_measured: np.ndarray, q_reference: np.ndarray, action: np.ndarray
    ) -> mink.SE3:
        """The TCP pose an action asks for."""
        reference = self.reference_pose(q_measured, q_reference)
        rotation = mink.SO3.exp(action[3:6] * self.max_rotation) @ reference.rotation()
        translation = reference.translation() + action[:3] * self.max_translation
        return mink.SE3.from_rotation_and_translation(rotation, translation)

    def arm_targets(
        self, q_measured: np.ndarray, q_reference: np.ndarray, action: np.ndarray
    ) -> np.ndarray:
        """Joint targets reaching :meth:`target_pose`, solved from ``q_reference``."""
        self._frame_task.set_target(self.target_pose(q_measured, q_reference, action))
        self._q[self._arm_qpos] = q_reference
        self._configuration.update(self._q)
        for _ in range(self.ik_iterations):
            velocity = mink.solve_ik(
                self._configuration,
                self._tasks,
                self.control_dt,
                solver="daqp",
                damping=1e-6,
                limits=self._limits,
            )
            self._configuration.integrate_inplace(velocity, self.control_dt)
        return self._configuration.q[self._arm_qpos].copy()
