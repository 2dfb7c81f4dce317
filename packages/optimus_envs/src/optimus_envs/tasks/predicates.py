"""Physical predicates evaluated on the live simulation: contact, holding, resting on.

Success is judged from these, never from what a planner intended, so a policy and the TAMP
expert are scored by the same physical criteria.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from optimus_envs.contacts import in_contact
from optimus_envs.errors import InvalidInputError, UnknownNameError
from optimus_envs.scene.index import SceneIndex
from optimus_envs.world_state import Fact


@dataclass(frozen=True)
class RestingTolerance:
    """How close to a clean, settled placement ``rests_on`` demands."""

    height: float = 0.005  # m between the bottom face and the support's top face
    tilt_deg: float = 10.0  # of the nearest box axis from vertical
    speed: float = 0.05  # m/s, so a block that is still falling does not count


@dataclass(frozen=True)
class _OrientedBox:
    position: np.ndarray
    rotation: np.ndarray
    half_extents: np.ndarray
    geoms: np.ndarray

    def vertical_half_height(self) -> float:
        return float(np.abs(self.rotation[2]) @ self.half_extents)

    def covers(self, point: np.ndarray) -> bool:
        """Whether ``point`` lies above or below this box's top face.

        The top face is spanned by the two axes other than the most vertical one, so a box
        lying on any of its faces has the right footprint.
        """
        offset = point - self.position
        offset[2] = 0.0
        vertical = int(np.argmax(np.abs(self.rotation[2])))
        return all(
            abs(float(self.rotation[:, axis] @ offset)) <= self.half_extents[axis]
            for axis in range(3)
            if axis != vertical
        )


def _finger_geoms(model: mujoco.MjModel, index: SceneIndex, finger: int) -> np.ndarray:
    return np.flatnonzero(
        (model.geom_bodyid == index.finger_bodies[finger]) & (model.geom_contype != 0)
    )


def held_objects(model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex) -> list[str]:
    """Objects pinched between the fingers: touching both the left and the right finger."""
    left, right = _finger_geoms(model, index, 0), _finger_geoms(model, index, 1)
    return [
        name
        for name, geoms in zip(index.object_names, index.object_geoms, strict=True)
        if in_contact(data, geoms, left) and in_contact(data, geoms, right)
    ]


def _object_box(model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex, name: str):
    slot = index.object_slot(name)
    body = index.object_bodies[slot]
    geom = index.object_geoms[slot][0]
    return _OrientedBox(
        position=data.xpos[body].copy(),
        rotation=data.xmat[body].reshape(3, 3).copy(),
        half_extents=model.geom_size[geom].copy(),
        geoms=index.object_geoms[slot],
    )


def _support_box(model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex, name: str):
    if name in index.object_names:
        if not _is_box_object(model, index, name):
            raise InvalidInputError(
                f"{name!r} is a mesh object; only blocks and surfaces support others."
            )
        return _object_box(model, data, index, name)
    if name not in index.surface_names:
        raise UnknownNameError(f"{name!r} is neither an object nor a surface of this scene.")
    geom = index.surface_geoms[index.surface_names.index(name)]
    return _OrientedBox(
        position=data.geom_xpos[geom].copy(),
        rotation=data.geom_xmat[geom].reshape(3, 3).copy(),
        half_extents=model.geom_size[geom].copy(),
        geoms=np.array([geom]),
    )


def touches(
    model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex, obj: str, support: str
) -> bool:
    """Whether object ``obj`` touches ``support`` (a block or a surface)."""
    support_geoms = _support_box(model, data, index, support).geoms
    return in_contact(data, index.object_geoms[index.object_slot(obj)], support_geoms)


def over_support(
    model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex, obj: str, support: str
) -> bool:
    """Whether the centre of object ``obj`` lies over (or under) the top face of ``support``."""
    body = index.object_bodies[index.object_slot(obj)]
    return _support_box(model, data, index, support).covers(data.xpos[body].copy())


def _is_box_object(model: mujoco.MjModel, index: SceneIndex, name: str) -> bool:
    geoms = index.object_geoms[index.object_slot(name)]
    return len(geoms) == 1 and model.geom_type[geoms[0]] == mujoco.mjtGeom.mjGEOM_BOX


def _object_speed(data: mujoco.MjData, index: SceneIndex, name: str) -> float:
    dof = index.object_dof[index.object_slot(name)]
    return float(np.linalg.norm(data.qvel[dof : dof + 3]))


def _mesh_rests_on(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    index: SceneIndex,
    upper: str,
    support: str,
    tolerance: RestingTolerance,
) -> bool:
    """A household object rests on a support in any stable pose: it touches the support,
    its centre of mass lies over (and above) the support's top face, it is nearly still,
    and it touches no rival support (another rung of the same shelf)."""
    slot = index.object_slot(upper)
    base = _support_box(model, data, index, support)
    if not in_contact(data, index.object_geoms[slot], base.geoms):
        return False
    rivals = index.group_rivals(support)
    if rivals.size and in_contact(data, index.object_geoms[slot], rivals):
        return False
    centre = data.xipos[index.object_bodies[slot]].copy()
    if not base.covers(centre):
        return False
    if centre[2] < base.position[2] + base.vertical_half_height():
        return False
    return _object_speed(data, index, upper) <= tolerance.speed


def rests_on(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    index: SceneIndex,
    upper: str,
    support: str,
    tolerance: RestingTolerance | None = None,
) -> bool:
    """Whether object ``upper`` sits settled on top of ``support`` (an object or a surface).

    A block must touch the support, have its centre above the support's top face, lie flat
    on a face (boxes are symmetric, so any face counts) and be nearly still. A mesh object
    (the household library) may rest in any pose; see :func:`_mesh_rests_on`.
    """
    tolerance = tolerance or RestingTolerance()
    if not _is_box_object(model, index, upper):
        return _mesh_rests_on(model, data, index, upper, support, tolerance)
    top = _object_box(model, data, index, upper)
    base = _support_box(model, data, index, support)
    if not in_contact(data, top.geoms, base.geoms):
        return False
    rivals = index.group_rivals(support)
    if rivals.size and in_contact(data, top.geoms, rivals):
        return False
    if not base.covers(top.position):
        return False
    if np.max(np.abs(top.rotation[2])) < np.cos(np.deg2rad(tolerance.tilt_deg)):
        return False
    support_top = base.position[2] + base.vertical_half_height()
    gap = top.position[2] - top.vertical_half_height() - support_top
    if abs(gap) > tolerance.height:
        return False
    return _object_speed(data, index, upper) <= tolerance.speed


def fact_holds(model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex, fact: Fact) -> bool:
    """Evaluate one goal fact physically. Supported: ``("On", upper, support)``."""
    if fact[0] == "On" and len(fact) == 3:
        return rests_on(model, data, index, fact[1], fact[2])
    raise InvalidInputError(f"Unsupported goal fact {fact!r}; goals are ('On', object, support).")


def goal_reached(
    model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex, goal: tuple[Fact, ...]
) -> bool:
    """All goal facts hold and the gripper holds nothing."""
    if held_objects(model, data, index):
        return False
    return all(fact_holds(model, data, index, fact) for fact in goal)
