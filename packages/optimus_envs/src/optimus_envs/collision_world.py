"""A private MuJoCo model and data for planners to pose the scene and query contacts.

:meth:`optimus_envs.OptimusEnv.collision_world` hands out a :class:`CollisionWorld` copied
from the live env. Planners move the arm, place objects and attach a held object here
without ever touching the env's own simulation. Queries run only MuJoCo's kinematics and
collision detection, no dynamics, so a check costs a few microseconds.

Contacts are reported between *entities*: a robot link or a movable object (named after its
body), or a fixed scene geom such as ``table`` or ``platform_target`` (named after the geom).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from optimus_envs.errors import UnknownNameError
from optimus_envs.robot.panda import FINGER_OPEN
from optimus_envs.scene.index import SceneIndex
from optimus_envs.world_state import Pose


@dataclass(frozen=True)
class Contact:
    """One contact between two entities; ``distance < 0`` is penetration depth."""

    entity_a: str
    entity_b: str
    distance: float


class CollisionWorld:
    """Kinematic scene copy with an optional object rigidly attached to the hand."""

    def __init__(self, model: mujoco.MjModel, qpos: np.ndarray, index: SceneIndex) -> None:
        self.model = copy.copy(model)
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = qpos
        self.index = index
        self._entity_of_geom, self.entity_names = self._entities()
        self._entity_id = {name: i for i, name in enumerate(self.entity_names)}
        robot_entities = {self._entity_of_geom[g] for g in index.robot_geoms}
        self.robot_entities = tuple(sorted(self.entity_names[e] for e in robot_entities))
        self._attached: tuple[int, np.ndarray] | None = None
        self._update()

    def _entities(self) -> tuple[np.ndarray, tuple[str, ...]]:
        names: list[str] = []
        of_geom = np.empty(self.model.ngeom, dtype=np.int64)
        for geom in range(self.model.ngeom):
            body = self.model.geom_bodyid[geom]
            name = self.model.geom(geom).name if body == 0 else self.model.body(body).name
            if name not in names:
                names.append(name)
            of_geom[geom] = names.index(name)
        return of_geom, tuple(names)

    # --- posing the scene -------------------------------------------------------------
    def set_arm_q(self, q: np.ndarray) -> None:
        """Set the seven arm joints (the attached object follows the hand)."""
        self.data.qpos[self.index.arm_qpos] = q
        self._update()

    def set_finger_q(self, opening: float = FINGER_OPEN) -> None:
        """Set both fingers' travel (metres each; 0 is closed)."""
        self.data.qpos[self.index.finger_qpos] = opening
        self._update()

    def set_object_pose(self, name: str, position: np.ndarray, quaternion: np.ndarray) -> None:
        address = self.index.object_qpos[self.index.object_slot(name)]
        self.data.qpos[address : address + 3] = position
        self.data.qpos[address + 3 : address + 7] = quaternion
        self._update()

    def object_pose(self, name: str) -> Pose:
        body = self.index.object_bodies[self.index.object_slot(name)]
        return Pose(self.data.xpos[body].copy(), self.data.xquat[body].copy())

    def tcp_pose(self) -> Pose:
        return Pose(
            self.data.xpos[self.index.tcp_body].copy(), self.data.xquat[self.index.tcp_body].copy()
        )

    def attach(self, name: str) -> None:
        """Rigidly attach object ``name`` to the hand at its current relative pose."""
        slot = self.index.object_slot(name)
        tcp = self.tcp_pose().matrix()
        obj = self.object_pose(name).matrix()
        self._attached = (slot, np.linalg.solve(tcp, obj))

    def detach(self) -> None:
        self._attached = None

    @property
    def attached_object(self) -> str | None:
        return None if self._attached is None else self.index.object_names[self._attached[0]]

    def _update(self) -> None:
        mujoco.mj_kinematics(self.model, self.data)
        if self._attached is not None:
            slot, tcp_from_object = self._attached
            tcp = np.eye(4)
            tcp[:3, :3] = self.data.xmat[self.index.tcp_body].reshape(3, 3)
            tcp[:3, 3] = self.data.xpos[self.index.tcp_body]
            world = tcp @ tcp_from_object
            address = self.index.object_qpos[slot]
            self.data.qpos[address : address + 3] = world[:3, 3]
            mujoco.mju_mat2Quat(self.data.qpos[address + 3 : address + 7], world[:3, :3].flatten())
            mujoco.mj_kinematics(self.model, self.data)

    # --- queries ----------------------------------------------------------------------
    def contacts(self) -> list[Contact]:
        """All contacts in the current configuration (including resting contacts)."""
        mujoco.mj_collision(self.model, self.data)
        n = self.data.ncon
        geoms = np.asarray(self.data.contact.geom[:n]).reshape(-1, 2)
        dist = np.asarray(self.data.contact.dist[:n])
        names = self.entity_names
        return [
            Contact(names[self._entity_of_geom[a]], names[self._entity_of_geom[b]], float(d))
            for (a, b), d in zip(geoms, dist, strict=True)
        ]

    def contact_entities(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Entity ids of both sides and the distance of every current contact (arrays).

        The fast path for planners that filter contacts with precomputed tables.
        """
        mujoco.mj_collision(self.model, self.data)
        n = self.data.ncon
        geoms = np.asarray(self.data.contact.geom[:n]).reshape(-1, 2)
        dist = np.asarray(self.data.contact.dist[:n])
        return self._entity_of_geom[geoms[:, 0]], self._entity_of_geom[geoms[:, 1]], dist

    def entity_ids(self, names: Iterable[str]) -> np.ndarray:
        """Integer ids of entities, for :meth:`in_collision`'s ``involving``."""
        try:
            return np.array([self._entity_id[n] for n in names], dtype=np.int64)
        except KeyError as error:
            raise UnknownNameError(f"No entity {error}; have {self.entity_names}.") from None

    def in_collision(
        self,
        allowed: Iterable[tuple[str, str]] = (),
        penetration_tolerance: float = 1e-4,
        involving: np.ndarray | None = None,
    ) -> bool:
        """Whether any pair not in ``allowed`` penetrates deeper than the tolerance.

        ``allowed`` names entity pairs in either order, for example the held object and the
        fingers, or an object and the surface it rests on. ``involving`` (ids from
        :meth:`entity_ids`) restricts the check to pairs with at least one of those
        entities, e.g. the robot and the held object, so that objects resting on each
        other never count.
        """
        mujoco.mj_collision(self.model, self.data)
        n = self.data.ncon
        if n == 0:
            return False
        geoms = np.asarray(self.data.contact.geom[:n]).reshape(-1, 2)
        dist = np.asarray(self.data.contact.dist[:n])
        entity_a = self._entity_of_geom[geoms[:, 0]]
        entity_b = self._entity_of_geom[geoms[:, 1]]
        colliding = dist < -penetration_tolerance
        if involving is not None:
            colliding &= np.isin(entity_a, involving) | np.isin(entity_b, involving)
        for name_a, name_b in allowed:
            a, b = self._entity_id[name_a], self._entity_id[name_b]
            colliding &= ~(
                ((entity_a == a) & (entity_b == b)) | ((entity_a == b) & (entity_b == a))
            )
        return bool(colliding.any())
