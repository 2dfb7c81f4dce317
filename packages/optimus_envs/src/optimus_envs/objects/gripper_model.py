"""A free-floating Panda hand with the env's exact gripper, for grasp validation.

The hand subtree (palm, fingers, finger joints, the gripper tendon and its actuator) is
copied from the very spec the environments build, so finger contact stiffness, priority,
friction, the 70 N squeeze limit and the servo gains are the env's, not an idealised
gripper's: a grasp that holds here holds on the robot. The palm is a mocap body, so the
validation script moves it kinematically (close, lift, shake) without an arm.

Shelf grasps also need the wrist behind the hand: ``panda_link7`` (with the flange) is bolted
to the hand, so it moves with it, and at 44 mm it reaches further from the approach axis
than the palm (32 mm, across the TCP's x axis). ``add_floating_gripper(with_wrist=True)``
adds its collision mesh to the floating hand; :func:`open_hand_points` gives the same
geometry as points in the TCP frame for geometric clearance checks. Links further back
(``panda_link6`` on) turn with joint 7, so their clearance is the arm planner's to check.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from optimus_envs.errors import InvalidInputError
from optimus_envs.robot import panda

PREFIX = "gripper/"
TARGET_BODY = "gripper_target"
WRIST_BODY = "panda_link7"  # bolted to the hand (through the flange, panda_link8)
WRIST_MESH = "wrist"
_HAND_BODIES = (panda.HAND_BODY, *panda.FINGER_BODIES)

# The open hand's collision geometry, measured in the TCP frame (open_hand_points; the
# tests check these against it): the palm is +-31.6 mm thick across the TCP's x axis (the
# axis perpendicular to the fingers and the approach), the wrist +-43.9 mm; the fingertips
# end 9.5 mm beyond the TCP along the approach, the palm's face is 37.4 mm behind it and the
# wrist ends 158 mm behind it.
HAND_HALF_THICKNESS = 0.0316
WRIST_HALF_THICKNESS = 0.0439


@dataclass(frozen=True)
class GripperIndex:
    """Addresses of the floating hand inside a compiled model."""

    mocap: int
    hand_body: int
    hand_qpos: int  # address of the palm's free joint (7 values)
    finger_qpos: np.ndarray
    actuator: int
    hand_geoms: np.ndarray
    finger_geoms: tuple[np.ndarray, np.ndarray]
    tcp_in_hand: np.ndarray  # 4x4 pose of the TCP in the palm frame

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> GripperIndex:
        def body(name: str) -> int:
            return body_id(model, PREFIX + name)

        hand, tcp = body(panda.HAND_BODY), body(panda.TCP_BODY)
        fingers = [body(name) for name in panda.FINGER_BODIES]
        colliding = model.geom_contype != 0
        joints = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, PREFIX + n)
            for n in panda.FINGER_JOINT_NAMES
        ]
        tcp_in_hand = np.eye(4)
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, model.body_quat[tcp])
        tcp_in_hand[:3, :3] = rotation.reshape(3, 3)
        tcp_in_hand[:3, 3] = model.body_pos[tcp]
        own = np.isin(model.geom_bodyid, [hand, tcp, *fingers]) & colliding
        return cls(
            mocap=int(model.body_mocapid[body_id(model, TARGET_BODY)]),
            hand_body=hand,
            hand_qpos=int(model.jnt_qposadr[model.body_jntadr[hand]]),
            finger_qpos=model.jnt_qposadr[joints].copy(),
            actuator=mujoco.mj_name2id(
                model, mujoco.mjtObj.mjOBJ_ACTUATOR, PREFIX + panda.GRIPPER_ACTUATOR_NAME
            ),
            hand_geoms=np.flatnonzero(own),
            finger_geoms=tuple(
                np.flatnonzero((model.geom_bodyid == f) & colliding) for f in fingers
            ),
            tcp_in_hand=tcp_in_hand,
        )


def body_id(model: mujoco.MjModel, name: str) -> int:
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if index < 0:
        raise InvalidInputError(
            f"The model has no body {name!r}; build it with add_floating_gripper."
        )
    return index


def add_floating_gripper(spec: mujoco.MjSpec, with_wrist: bool = False) -> None:
    """Add the env's Panda hand to ``spec``, free and welded to a mocap target body.

    ``with_wrist`` adds the collision mesh of ``panda_link7`` (the wrist and flange behind
    the palm) to the hand body, where the arm holds it; without it the model is the one
    today's grasp sets were validated with. The weld (the model's only one) is soft: a held
    0.4 kg object pulls the hand a centimetre or more below its target.
    """
    source = panda.build_panda_spec(with_visuals=False)
    spec.worldbody.add_body(name=TARGET_BODY, mocap=True)
    frame = spec.worldbody.add_frame()
    hand = frame.attach_body(source.body(panda.HAND_BODY), PREFIX, "")
    hand.pos, hand.quat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
    hand.add_freejoint(name=PREFIX + "hand_joint")
    if with_wrist:
        palm = next(g for g in hand.geoms if g.contype or g.conaffinity)
        for index, points in enumerate(_collision_points_in_hand()[WRIST_BODY]):
            name = f"{PREFIX}{WRIST_MESH}_{index}"
            spec.add_mesh(name=name, uservert=points.astype(np.float32).ravel().tolist())
            hand.add_geom(
                name=name,
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=name,
                contype=palm.contype,
                conaffinity=palm.conaffinity,
                group=panda.COLLISION_GROUP,
                density=0.0,  # the hand keeps the URDF's inertia
            )
    spec.add_equality(
        type=mujoco.mjtEq.mjEQ_WELD,
        name1=TARGET_BODY,
        name2=PREFIX + panda.HAND_BODY,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        solref=[0.01, 1.0],
    )


@functools.cache
def _collision_points_in_hand() -> dict[str, tuple[np.ndarray, ...]]:
    """Per body of the hand and wrist: each collision geom's vertices in the palm frame.

    Measured on the env's compiled Panda with the fingers open (mesh vertices as MuJoCo
    collides with them: their convex hull; boxes as their eight corners).
    """
    model = panda.build_panda_spec(with_visuals=False).compile()
    data = mujoco.MjData(model)
    joints = [model.joint(name).qposadr[0] for name in panda.FINGER_JOINT_NAMES]
    data.qpos[joints] = panda.FINGER_OPEN
    mujoco.mj_forward(model, data)
    hand = body_id(model, panda.HAND_BODY)
    rotation, origin = data.xmat[hand].reshape(3, 3), data.xpos[hand]
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    points: dict[str, list[np.ndarray]] = {name: [] for name in (*_HAND_BODIES, WRIST_BODY)}
    for geom in range(model.ngeom):
        name = model.body(model.geom_bodyid[geom]).name
        if name not in points or (model.geom_contype[geom] == 0 == model.geom_conaffinity[geom]):
            continue
        if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_MESH:
            mesh = model.geom_dataid[geom]
            start = model.mesh_vertadr[mesh]
            local = model.mesh_vert[start : start + model.mesh_vertnum[mesh]].astype(float)
        elif model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_BOX:
            local = corners * model.geom_size[geom]
        else:
            raise InvalidInputError(
                f"Unexpected collision geom type {model.geom_type[geom]} on {name}."
            )
        world = local @ data.geom_xmat[geom].reshape(3, 3).T + data.geom_xpos[geom]
        in_hand = (world - origin) @ rotation
        in_hand.setflags(write=False)
        points[name].append(in_hand)
    return {name: tuple(parts) for name, parts in points.items()}


@functools.cache
def open_hand_points(with_wrist: bool = True) -> np.ndarray:
    """(N, 3) points of the open hand's collision geometry in the TCP frame.

    The palm, both open fingers and (``with_wrist``) ``panda_link7``. A grasp pose ``T``
    (TCP in some frame) puts them at ``T[:3, :3] @ p + T[:3, 3]``; since every geom is convex
    (MuJoCo collides with hulls), the hand clears a plane iff all these points do.
    """
    parts = _collision_points_in_hand()
    bodies = (*_HAND_BODIES, WRIST_BODY) if with_wrist else _HAND_BODIES
    in_hand = np.concatenate([p for body in bodies for p in parts[body]])
    model = panda.build_panda_spec(with_visuals=False).compile()
    tcp = body_id(model, panda.TCP_BODY)
    tcp_rotation = np.zeros(9)
    mujoco.mju_quat2Mat(tcp_rotation, model.body_quat[tcp])
    # TCP in the palm frame (a fixed child of the palm): p_tcp = R^T (p_hand - t).
    points = (in_hand - model.body_pos[tcp]) @ tcp_rotation.reshape(3, 3)
    points.setflags(write=False)
    return points
