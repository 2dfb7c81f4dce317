"""Validate grasp candidates in MuJoCo: approach, close, lift, shake, still held.

ACRONYM's protocol with our physics and our gripper: the env's finger contacts and its
force-limited squeeze (see :mod:`gripper_model`). Unlike ACRONYM, whose objects float while
the gripper closes, the object stands on a table plane (its frame's z = 0) under gravity,
as in every task: the first finger to touch pushes it against the table's friction, and a
rim pinch that would centre a floating basket leaves a standing one to pivot when lifted.

A candidate fails if the open hand, or the hand 5 or 10 cm back along its approach,
penetrates the object or the table (it could not get there); if after closing the object
does not touch both fingers; or if by the end of the shake it has dropped, slid more than
``max_slip`` or turned more than ``max_rotation_slip_deg`` relative to the hand (ACRONYM's
linear and angular object motion during shaking): a basket that pivots by 15 degrees in the
hand is held, but a planner placing it where it meant to would hit a bin's wall with it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from optimus_envs.contacts import in_contact
from optimus_envs.control.gripper import GripperRamp
from optimus_envs.objects.asset import ObjectAsset
from optimus_envs.objects.decomposition import ConvexDecomposition
from optimus_envs.objects.gripper_model import GripperIndex, add_floating_gripper
from optimus_envs.objects.mjspec import add_mesh_object
from optimus_envs.robot import panda

OBJECT_BODY = "object"
SUPPORT_GEOM = "support_plane"
# Where the object floats during validation: well clear of everything.
OBJECT_ORIGIN = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class ValidationSettings:
    """Timings (s) and thresholds of the physics test."""

    close_time: float = 0.5
    lift_height: float = 0.1
    lift_time: float = 0.5
    shake_amplitude: float = 0.04  # m, along world x and z
    shake_frequency: float = 2.0  # Hz
    shake_time: float = 1.0
    hold_time: float = 0.3
    max_slip: float = 0.02  # m of object motion relative to the hand
    max_rotation_slip_deg: float = 5.0
    penetration_tolerance: float = 1e-3
    approach_offsets: tuple[float, ...] = (0.05, 0.1)


class GraspValidator:
    """One compiled scene (floating hand + object) that tests candidates one after another."""

    def __init__(
        self,
        asset: ObjectAsset,
        decomposition: ConvexDecomposition,
        settings: ValidationSettings | None = None,
    ) -> None:
        self.settings = settings or ValidationSettings()
        spec = mujoco.MjSpec()
        panda.configure_physics(spec)
        add_floating_gripper(spec)
        add_mesh_object(spec, OBJECT_BODY, asset, decomposition, asset.material.rgba)
        # The table the object stands on.
        spec.worldbody.add_geom(
            name=SUPPORT_GEOM,
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[1.0, 1.0, 0.01],
            pos=list(OBJECT_ORIGIN),
        )
        self.model = spec.compile()
        self._support = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, SUPPORT_GEOM)
        self.data = mujoco.MjData(self.model)
        self.gripper = GripperIndex.from_model(self.model)
        body = self.model.body(OBJECT_BODY).id
        self._object_qpos = self.model.jnt_qposadr[self.model.body_jntadr[body]]
        self._object_body = body
        self._object_geoms = np.flatnonzero(
            (self.model.geom_bodyid == body) & (self.model.geom_contype != 0)
        )
        self._hand_from_tcp = np.linalg.inv(self.gripper.tcp_in_hand)
        self._ramp = GripperRamp(self.model.opt.timestep)

    # --- scene posing -------------------------------------------------------------------
    def _reset(self, hand_in_world: np.ndarray) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._object_qpos : self._object_qpos + 3] = OBJECT_ORIGIN
        self.data.qpos[self._object_qpos + 3 : self._object_qpos + 7] = (1.0, 0.0, 0.0, 0.0)
        self.data.qpos[self.gripper.finger_qpos] = panda.FINGER_OPEN
        self.data.ctrl[self.gripper.actuator] = panda.FINGER_OPEN
        self._set_hand(hand_in_world)
        address = self.gripper.hand_qpos
        self.data.qpos[address : address + 3] = hand_in_world[:3, 3]
        mujoco.mju_mat2Quat(
            self.data.qpos[address + 3 : address + 7], hand_in_world[:3, :3].ravel()
        )
        mujoco.mj_forward(self.model, self.data)

    def _set_hand(self, hand_in_world: np.ndarray) -> None:
        mocap = self.gripper.mocap
        self.data.mocap_pos[mocap] = hand_in_world[:3, 3]
        mujoco.mju_mat2Quat(self.data.mocap_quat[mocap], hand_in_world[:3, :3].ravel())

    def _hand_blocked(self) -> bool:
        """Whether the hand penetrates the object or the support plane under it."""
        mujoco.mj_collision(self.model, self.data)
        n = self.data.ncon
        geoms = np.asarray(self.data.contact.geom[:n]).reshape(-1, 2)
        deep = np.asarray(self.data.contact.dist[:n]) < -self.settings.penetration_tolerance
        hand = np.isin(geoms, self.gripper.hand_geoms).any(axis=1)
        obstacle = np.isin(geoms, [*self._object_geoms, self._support]).any(axis=1)
        return bool(np.any(deep & hand & obstacle))

    # --- the test ---------------------------------------------------------------------
    def _hand_pose(self, tcp_in_object: np.ndarray) -> np.ndarray:
        world_from_object = np.eye(4)
        world_from_object[:3, 3] = OBJECT_ORIGIN
        return world_from_object @ tcp_in_object @ self._hand_from_tcp

    def _simulate(self, duration: float, hand_path: Callable[[float], np.ndarray] | None) -> None:
        steps = max(1, round(duration / self.model.opt.timestep))
        for step in range(steps):
            if hand_path is not None:
                self._set_hand(hand_path((step + 1) / steps))
            self.data.ctrl[self.gripper.actuator] = self._ramp.next_ctrl(
                self.data.ctrl[self.gripper.actuator], 1.0
            )
            mujoco.mj_step(self.model, self.data)

    def _touches_both_fingers(self) -> bool:
        mujoco.mj_forward(self.model, self.data)
        left, right = self.gripper.finger_geoms
        return in_contact(self.data, self._object_geoms, left) and in_contact(
            self.data, self._object_geoms, right
        )

    def _object_in_hand(self) -> tuple[np.ndarray, np.ndarray]:
        """The object's position and rotation in the (simulated, welded) palm's frame."""
        hand = self.gripper.hand_body
        rotation = self.data.xmat[hand].reshape(3, 3)
        position = rotation.T @ (self.data.xpos[self._object_body] - self.data.xpos[hand])
        return position, rotation.T @ self.data.xmat[self._object_body].reshape(3, 3)

    def test(self, tcp_in_object: np.ndarray) -> tuple[bool, float, str]:
        """Run the protocol for one TCP pose in the object frame."""
        s = self.settings
        grasp_hand = self._hand_pose(tcp_in_object)
        for offset in (0.0, *s.approach_offsets):
            back = grasp_hand.copy()
            back[:3, 3] -= grasp_hand[:3, 2] * offset
            self._reset(back)
            if self._hand_blocked():
                return False, 0.0, "collision" if offset == 0.0 else "approach blocked"
        self._reset(grasp_hand)
        self._simulate(s.close_time, None)
        width = float(self.data.qpos[self.gripper.finger_qpos].sum())
        if not self._touches_both_fingers():
            return False, width, "not pinched"
        closed, closed_rotation = self._object_in_hand()
        lifted = grasp_hand.copy()

        def lift(fraction: float) -> np.ndarray:
            lifted[:3, 3] = grasp_hand[:3, 3] + [0.0, 0.0, s.lift_height * fraction]
            return lifted

        self._simulate(s.lift_time, lift)
        top = lifted.copy()
        shaken = top.copy()

        def shake(fraction: float) -> np.ndarray:
            phase = np.sin(2 * np.pi * s.shake_frequency * s.shake_time * fraction)
            shaken[:3, 3] = top[:3, 3] + s.shake_amplitude * phase * np.array([1.0, 0.0, 1.0])
            return shaken

        self._simulate(s.shake_time, shake)
        self._set_hand(top)
        self._simulate(s.hold_time, None)
        position, rotation = self._object_in_hand()
        slip = float(np.linalg.norm(position - closed))
        cosine = (np.trace(closed_rotation.T @ rotation) - 1.0) / 2.0
        turn = float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))
        if not self._touches_both_fingers():
            return False, width, "dropped"
        if slip > s.max_slip:
            return False, width, f"slipped {slip * 1000:.0f} mm"
        if turn > s.max_rotation_slip_deg:
            return False, width, f"turned {turn:.0f} deg"
        return True, width, ""
