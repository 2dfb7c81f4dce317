"""A free-floating Panda hand with the env's exact gripper, for grasp validation.

The hand subtree (palm, fingers, finger joints, the gripper tendon and its actuator) is
copied from the very spec the environments build, so finger contact stiffness, priority,
friction, the 70 N squeeze limit and the servo gains are the env's, not an idealised
gripper's: a grasp that holds here holds on the robot. The palm is a mocap body, so the
validation script moves it kinematically (close, lift, shake) without an arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from optimus_envs.errors import InvalidInputError
from optimus_envs.robot import panda

PREFIX = "gripper/"
TARGET_BODY = "gripper_target"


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


def add_floating_gripper(spec: mujoco.MjSpec) -> None:
    """Add the env's Panda hand to ``spec``, free and welded to a mocap target body."""
    source = panda.build_panda_spec(with_visuals=False)
    spec.worldbody.add_body(name=TARGET_BODY, mocap=True)
    frame = spec.worldbody.add_frame()
    hand = frame.attach_body(source.body(panda.HAND_BODY), PREFIX, "")
    hand.pos, hand.quat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
    hand.add_freejoint(name=PREFIX + "hand_joint")
    spec.add_equality(
        type=mujoco.mjtEq.mjEQ_WELD,
        name1=TARGET_BODY,
        name2=PREFIX + panda.HAND_BODY,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        solref=[0.01, 1.0],
    )
