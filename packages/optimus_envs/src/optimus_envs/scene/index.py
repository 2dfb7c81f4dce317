"""Name-to-index lookups into a compiled scene, resolved once per model."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from optimus_envs.errors import InvalidInputError, UnknownNameError
from optimus_envs.robot import panda


def _ids(model: mujoco.MjModel, kind: mujoco.mjtObj, names: tuple[str, ...]) -> np.ndarray:
    ids = np.array([mujoco.mj_name2id(model, kind, name) for name in names], dtype=np.int64)
    if (ids < 0).any():
        missing = [n for n, i in zip(names, ids, strict=True) if i < 0]
        raise InvalidInputError(f"Model lacks {kind.name} {missing}.")
    return ids


@dataclass(frozen=True)
class SceneIndex:
    """Addresses of the robot's and the objects' state inside ``MjModel``/``MjData``."""

    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    finger_qpos: np.ndarray
    arm_actuators: np.ndarray
    gripper_actuator: int
    tcp_body: int
    base_body: int
    finger_bodies: np.ndarray
    robot_geoms: np.ndarray
    object_names: tuple[str, ...]
    object_bodies: np.ndarray
    object_qpos: np.ndarray  # (n_objects,) address of each free joint's 7 qpos values
    object_dof: np.ndarray  # (n_objects,) address of each free joint's 6 dofs
    object_geoms: tuple[np.ndarray, ...]
    surface_names: tuple[str, ...]
    surface_geoms: np.ndarray
    # Per surface, the group of supports it excludes (FixedBoxSpec.support_group) or None.
    surface_groups: tuple[str | None, ...] = ()

    @classmethod
    def from_model(
        cls,
        model: mujoco.MjModel,
        object_names: tuple[str, ...],
        surface_names: tuple[str, ...],
        surface_groups: tuple[str | None, ...] = (),
    ) -> SceneIndex:
        joint = mujoco.mjtObj.mjOBJ_JOINT
        arm_joints = _ids(model, joint, panda.ARM_JOINT_NAMES)
        finger_joints = _ids(model, joint, panda.FINGER_JOINT_NAMES)
        object_bodies = _ids(model, mujoco.mjtObj.mjOBJ_BODY, object_names)
        object_joints = model.body_jntadr[object_bodies]
        robot_bodies = {
            i for i in range(model.nbody) if model.body(i).name.startswith(panda.ROBOT_BODY_PREFIX)
        }
        colliding = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
        robot_geoms = np.array(
            [g for g in range(model.ngeom) if model.geom_bodyid[g] in robot_bodies and colliding[g]]
        )
        return cls(
            arm_qpos=model.jnt_qposadr[arm_joints].copy(),
            arm_dof=model.jnt_dofadr[arm_joints].copy(),
            finger_qpos=model.jnt_qposadr[finger_joints].copy(),
            arm_actuators=_ids(model, mujoco.mjtObj.mjOBJ_ACTUATOR, panda.ARM_ACTUATOR_NAMES),
            gripper_actuator=int(
                _ids(model, mujoco.mjtObj.mjOBJ_ACTUATOR, (panda.GRIPPER_ACTUATOR_NAME,))[0]
            ),
            tcp_body=int(_ids(model, mujoco.mjtObj.mjOBJ_BODY, (panda.TCP_BODY,))[0]),
            base_body=int(_ids(model, mujoco.mjtObj.mjOBJ_BODY, (panda.BASE_BODY,))[0]),
            finger_bodies=_ids(model, mujoco.mjtObj.mjOBJ_BODY, panda.FINGER_BODIES),
            robot_geoms=robot_geoms,
            object_names=object_names,
            object_bodies=object_bodies,
            object_qpos=model.jnt_qposadr[object_joints].copy(),
            object_dof=model.jnt_dofadr[object_joints].copy(),
            object_geoms=tuple(np.flatnonzero(model.geom_bodyid == body) for body in object_bodies),
            surface_names=surface_names,
            surface_geoms=_ids(model, mujoco.mjtObj.mjOBJ_GEOM, surface_names),
            surface_groups=surface_groups or (None,) * len(surface_names),
        )

    def group_rivals(self, surface: str) -> np.ndarray:
        """The geoms of the other surfaces in ``surface``'s support group (none if it has
        no group)."""
        if surface not in self.surface_names:
            return np.zeros(0, dtype=np.int64)
        group = self.surface_groups[self.surface_names.index(surface)]
        if group is None:
            return np.zeros(0, dtype=np.int64)
        return np.array(
            [
                geom
                for name, geom, other in zip(
                    self.surface_names, self.surface_geoms, self.surface_groups, strict=True
                )
                if other == group and name != surface
            ],
            dtype=np.int64,
        )

    def object_slot(self, name: str) -> int:
        try:
            return self.object_names.index(name)
        except ValueError:
            raise UnknownNameError(f"No object {name!r}; have {list(self.object_names)}.") from None
