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

Shelf grasps (``ValidationSettings.shelf``) are validated the same way inside a shelf. A
board (:class:`ShelfValidation`: 0.25 m deep, 0.5 m wide, 2 cm thick) hangs
:data:`~optimus_envs.objects.shelf.SHELF_CLEARANCE` (0.28 m) above the support, its front
edge facing the approach: the approach's horizontal part, or the TCP's x axis for a
vertical approach. The object stands against the board's back (the deepest the hand has
to reach), and the floating hand carries the wrist (``panda_link7``), which is thicker than
the palm. The open hand at the grasp and 5 and 10 cm back must not penetrate the object,
the support or that board; after closing the hand lifts the object ``lift_height`` (3 cm)
off its board, withdraws horizontally by the shelf's depth plus ``withdraw_margin`` (which
takes anything that stood on the rung out from under the board), and only then lifts 10 cm
and shakes as above. Touching the board (hand or object) or the support (hand) while in the
shelf fails the grasp.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from optimus_envs.contacts import TOUCH_DISTANCE, in_contact
from optimus_envs.control.gripper import GripperRamp
from optimus_envs.objects.asset import ObjectAsset
from optimus_envs.objects.decomposition import ConvexDecomposition
from optimus_envs.objects.gripper_model import GripperIndex, add_floating_gripper
from optimus_envs.objects.mjspec import add_mesh_object
from optimus_envs.objects.shelf import (
    SHELF_BOARD_THICKNESS,
    SHELF_CLEARANCE,
    SHELF_DEPTH,
    SHELF_WIDTH,
)
from optimus_envs.robot import panda

OBJECT_BODY = "object"
SUPPORT_GEOM = "support_plane"
CEILING_BODY = "shelf_ceiling"
CEILING_GEOM = "shelf_ceiling"
# Where the object floats during validation: well clear of everything.
OBJECT_ORIGIN = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class ShelfValidation:
    """The shelf around a shelf grasp: the board above, and how the hand gets out (s, m)."""

    clearance: float = SHELF_CLEARANCE  # support to the underside of the board above
    depth: float = SHELF_DEPTH
    width: float = SHELF_WIDTH
    board_thickness: float = SHELF_BOARD_THICKNESS
    lift_height: float = 0.03  # off the support, before withdrawing
    lift_time: float = 0.3
    withdraw_margin: float = 0.02  # beyond the shelf's depth
    withdraw_time: float = 1.0
    # How stiffly the floating hand follows its target from the reset until it is out of
    # the shelf. The table-top protocol's soft weld lets a held can pull the hand 1 to 3 cm
    # below its target, which would turn the 3 cm lift into dragging the object along its
    # board; the arm's servos (kp 4500) hold the hand within a millimetre, this weld within
    # a few. Out of the shelf the weld is the table-top protocol's again, so the final lift
    # and shake are exactly today's.
    hand_weld_solref: tuple[float, float] = (0.004, 1.0)
    hand_weld_solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)

    @property
    def withdraw_distance(self) -> float:
        return self.depth + self.withdraw_margin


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
    # None: today's protocol on an open table. Left out of the grasp cache key while None.
    shelf: ShelfValidation | None = None


class GraspValidator:
    """One compiled scene (floating hand + object) that tests candidates one after another."""

    def __init__(
        self,
        asset: ObjectAsset,
        decomposition: ConvexDecomposition,
        settings: ValidationSettings | None = None,
    ) -> None:
        self.settings = settings or ValidationSettings()
        shelf = self.settings.shelf
        spec = mujoco.MjSpec()
        panda.configure_physics(spec)
        add_floating_gripper(spec, with_wrist=shelf is not None)
        add_mesh_object(spec, OBJECT_BODY, asset, decomposition, asset.material.rgba)
        # The table the object stands on.
        spec.worldbody.add_geom(
            name=SUPPORT_GEOM,
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[1.0, 1.0, 0.01],
            pos=list(OBJECT_ORIGIN),
        )
        if shelf is not None:
            # The board above: a mocap body, placed for each grasp (see _shelf_board).
            spec.worldbody.add_body(name=CEILING_BODY, mocap=True).add_geom(
                name=CEILING_GEOM,
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[shelf.depth / 2, shelf.width / 2, shelf.board_thickness / 2],
            )
            self._hull_vertices = np.asarray(asset.mesh.convex_hull.vertices, float)
        self.model = spec.compile()
        self._support = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, SUPPORT_GEOM)
        self._ceiling = np.array(
            [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, CEILING_GEOM)]
        )
        self._obstacles = np.array(
            [self._support, *(self._ceiling if shelf is not None else [])], dtype=int
        )
        self._board_pose = np.eye(4)
        self.data = mujoco.MjData(self.model)
        self.gripper = GripperIndex.from_model(self.model)
        body = self.model.body(OBJECT_BODY).id
        self._object_qpos = self.model.jnt_qposadr[self.model.body_jntadr[body]]
        self._object_body = body
        self._object_geoms = np.flatnonzero(
            (self.model.geom_bodyid == body) & (self.model.geom_contype != 0)
        )
        self._hand_from_tcp = np.linalg.inv(self.gripper.tcp_in_hand)
        self._geom_kind = np.zeros(self.model.ngeom, dtype=np.int64)
        self._geom_kind[self.gripper.hand_geoms] = self._HAND
        self._geom_kind[self._object_geoms] = self._OBJECT
        self._geom_kind[self._support] = self._SUPPORT
        if shelf is not None:
            self._geom_kind[self._ceiling] = self._BOARD
        self._ramp = GripperRamp(self.model.opt.timestep)
        (self._weld,) = np.flatnonzero(self.model.eq_type == mujoco.mjtEq.mjEQ_WELD)
        self._table_weld = (
            self.model.eq_solref[self._weld].copy(),
            self.model.eq_solimp[self._weld].copy(),
        )

    def _set_weld(self, solref: np.ndarray, solimp: np.ndarray) -> None:
        self.model.eq_solref[self._weld] = solref
        self.model.eq_solimp[self._weld] = solimp

    # --- scene posing -------------------------------------------------------------------
    def _reset(self, hand_in_world: np.ndarray) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._object_qpos : self._object_qpos + 3] = OBJECT_ORIGIN
        self.data.qpos[self._object_qpos + 3 : self._object_qpos + 7] = (1.0, 0.0, 0.0, 0.0)
        self.data.qpos[self.gripper.finger_qpos] = panda.FINGER_OPEN
        self.data.ctrl[self.gripper.actuator] = panda.FINGER_OPEN
        self._set_hand(hand_in_world)
        if self.settings.shelf is not None:  # mj_resetData put the board back at its origin
            board = self.model.body(CEILING_BODY).mocapid[0]
            self.data.mocap_pos[board] = self._board_pose[:3, 3]
            mujoco.mju_mat2Quat(self.data.mocap_quat[board], self._board_pose[:3, :3].ravel())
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
        """Whether the hand penetrates the object, the support under it or the board above."""
        mujoco.mj_collision(self.model, self.data)
        n = self.data.ncon
        geoms = np.asarray(self.data.contact.geom[:n]).reshape(-1, 2)
        deep = np.asarray(self.data.contact.dist[:n]) < -self.settings.penetration_tolerance
        hand = np.isin(geoms, self.gripper.hand_geoms).any(axis=1)
        obstacle = np.isin(geoms, [*self._object_geoms, *self._obstacles]).any(axis=1)
        return bool(np.any(deep & hand & obstacle))

    def _shelf_board(self, tcp_in_object: np.ndarray, shelf: ShelfValidation) -> np.ndarray:
        """The board above, in the world, for a grasp: its front edge faces the approach.

        Returns the unit horizontal direction into the shelf (the board's depth axis).
        """
        inward = tcp_in_object[:3, 2].copy()
        inward[2] = 0.0
        if np.linalg.norm(inward) < 1e-3:  # straight down: any side will do
            inward = tcp_in_object[:3, 0].copy()
            inward[2] = 0.0
            if np.linalg.norm(inward) < 1e-3:
                inward = np.array([1.0, 0.0, 0.0])
        inward /= np.linalg.norm(inward)
        lateral = np.cross([0.0, 0.0, 1.0], inward)
        back = float(np.max(self._hull_vertices @ inward))  # the object against the back
        pose = np.eye(4)
        pose[:3, :3] = np.column_stack([inward, lateral, [0.0, 0.0, 1.0]])
        pose[:3, 3] = (
            OBJECT_ORIGIN
            + inward * (back - shelf.depth / 2)
            + [0.0, 0.0, shelf.clearance + shelf.board_thickness / 2]
        )
        self._board_pose = pose
        return inward

    def _in_shelf_contact(self) -> str:
        """Why the hand or the object touches the shelf now, or "" if neither does.

        Checked after every physics step, so by geom kind rather than with ``in_contact``.
        """
        n = self.data.ncon
        if n == 0:
            return ""
        pairs = self._geom_kind[np.asarray(self.data.contact.geom[:n])]
        touching = np.asarray(self.data.contact.dist[:n]) <= TOUCH_DISTANCE
        kinds = np.bitwise_or(pairs[:, 0], pairs[:, 1])[touching]
        for both, reason in self._SHELF_CONTACTS:
            if np.any(kinds == both):
                return reason
        return ""

    _HAND, _OBJECT, _BOARD, _SUPPORT = 1, 2, 4, 8
    _SHELF_CONTACTS = (
        (_HAND | _BOARD, "hand hit the board above"),
        (_OBJECT | _BOARD, "object hit the board above"),
        (_HAND | _SUPPORT, "hand hit the support"),
    )

    def _hand_pose(self, tcp_in_object: np.ndarray) -> np.ndarray:
        world_from_object = np.eye(4)
        world_from_object[:3, 3] = OBJECT_ORIGIN
        return world_from_object @ tcp_in_object @ self._hand_from_tcp

    def _simulate(
        self,
        duration: float,
        hand_path: Callable[[float], np.ndarray] | None,
        watch: Callable[[], str] | None = None,
    ) -> str:
        """Step with the gripper closing; stops early with ``watch``'s reason if it gives one."""
        steps = max(1, round(duration / self.model.opt.timestep))
        for step in range(steps):
            if hand_path is not None:
                self._set_hand(hand_path((step + 1) / steps))
            self.data.ctrl[self.gripper.actuator] = self._ramp.next_ctrl(
                self.data.ctrl[self.gripper.actuator], 1.0
            )
            mujoco.mj_step(self.model, self.data)
            if watch is not None and (reason := watch()):
                return reason
        return ""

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
        if s.shelf is not None:
            inward = self._shelf_board(tcp_in_object, s.shelf)
            self._set_weld(np.array(s.shelf.hand_weld_solref), np.array(s.shelf.hand_weld_solimp))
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
        start = grasp_hand
        if s.shelf is not None:
            start, reason = self._leave_shelf(grasp_hand, inward, s.shelf)
            if reason:
                return False, width, reason
            self._set_weld(*self._table_weld)
        lifted = start.copy()

        def lift(fraction: float) -> np.ndarray:
            lifted[:3, 3] = start[:3, 3] + [0.0, 0.0, s.lift_height * fraction]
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

    def _leave_shelf(
        self, grasp_hand: np.ndarray, inward: np.ndarray, shelf: ShelfValidation
    ) -> tuple[np.ndarray, str]:
        """Lift off the board, withdraw out of the shelf; the hand pose outside, or why not."""
        lifted = grasp_hand.copy()
        moving = grasp_hand.copy()

        def lift(fraction: float) -> np.ndarray:
            moving[:3, 3] = grasp_hand[:3, 3] + [0.0, 0.0, shelf.lift_height * _smooth(fraction)]
            return moving

        lifted[:3, 3] = lift(1.0)[:3, 3]
        reason = self._simulate(shelf.lift_time, lift, self._in_shelf_contact)
        if reason:
            return lifted, reason
        outside = lifted.copy()

        def withdraw(fraction: float) -> np.ndarray:
            moving[:3, 3] = lifted[:3, 3] - inward * shelf.withdraw_distance * _smooth(fraction)
            return moving

        outside[:3, 3] = withdraw(1.0)[:3, 3]
        reason = self._simulate(shelf.withdraw_time, withdraw, self._in_shelf_contact)
        if not reason and not self._touches_both_fingers():
            reason = "dropped in the shelf"
        return outside, reason


def _smooth(fraction: float) -> float:
    """A rest-to-rest profile (half a cosine) for the moves inside the shelf.

    Like a planner's time-parameterised path, it starts and ends at rest: a step to full speed
    would jerk the hand along the approach, which the grasp resists only by friction.
    """
    return 0.5 - 0.5 * float(np.cos(np.pi * fraction))
