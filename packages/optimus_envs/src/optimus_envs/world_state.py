"""The privileged, immutable snapshot of a scene that planners work from.

:meth:`optimus_envs.OptimusEnv.oracle` returns a :class:`WorldState`. It carries everything a
task-and-motion planner needs (robot kinematics and limits, object poses and shapes, support
surfaces and the symbolic goal) without any MuJoCo types, so planners can be written and
tested against plain data. Arrays are read-only copies.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from optimus_envs.errors import InvalidInputError, UnknownNameError

Fact = tuple[str, ...]
"""A ground atom such as ``("On", "cube_1", "cube_0")``."""


def _frozen(values: object, shape: tuple[int, ...]) -> np.ndarray:
    array = np.array(values, dtype=np.float64)
    if array.shape != shape:
        raise InvalidInputError(f"Expected shape {shape}, got {array.shape}.")
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class Pose:
    """A rigid pose in the world frame: position (m) and unit quaternion (w, x, y, z)."""

    position: np.ndarray
    quaternion: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _frozen(self.position, (3,)))
        quat = _frozen(self.quaternion, (4,))
        norm = float(np.linalg.norm(quat))
        if not np.isclose(norm, 1.0, atol=1e-6):
            raise InvalidInputError(f"Pose quaternion must be unit length, got norm {norm:.6f}.")
        object.__setattr__(self, "quaternion", quat)

    def rotation_matrix(self) -> np.ndarray:
        w, x, y, z = self.quaternion
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous transform."""
        transform = np.eye(4)
        transform[:3, :3] = self.rotation_matrix()
        transform[:3, 3] = self.position
        return transform


@dataclass(frozen=True)
class BoxGeometry:
    """A box, described by its half-extents along its own axes (m)."""

    half_extents: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "half_extents", _frozen(self.half_extents, (3,)))

    def vertical_extent(self, rotation: np.ndarray) -> tuple[float, float]:
        """How far the box reaches below and above its origin when turned by ``rotation``."""
        half_height = float(np.abs(rotation[2]) @ self.half_extents)
        return half_height, half_height


def _frozen_array(values: object, dtype: type, columns: int | None = None) -> np.ndarray:
    array = np.array(values, dtype=dtype)
    if columns is not None and (array.ndim != 2 or array.shape[1] != columns):
        raise InvalidInputError(f"Expected an (N, {columns}) array, got shape {array.shape}.")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class MeshGeometry:
    """A household object of the library, in its object frame (upright, lowest point z=0).

    ``vertices``/``faces`` are the visual mesh, ``convex_parts`` the CoACD hulls the
    simulation collides (vertex arrays), ``grasps`` the TCP poses (N, 4, 4) in the object
    frame that held in MuJoCo with the env's gripper and ``grasp_widths`` their finger
    openings (m). ``shelf_grasps``/``shelf_grasp_widths`` are the grasps that approach
    horizontally and held when validated under a shelf's rung (empty unless the task
    needs them). ``library_name`` and ``category`` identify the object in the library.
    """

    library_name: str
    category: str
    vertices: np.ndarray
    faces: np.ndarray
    convex_parts: tuple[np.ndarray, ...]
    grasps: np.ndarray
    grasp_widths: np.ndarray
    shelf_grasps: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 4)))
    shelf_grasp_widths: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", _frozen_array(self.vertices, np.float64, 3))
        object.__setattr__(self, "faces", _frozen_array(self.faces, np.int64, 3))
        parts = tuple(_frozen_array(p, np.float64, 3) for p in self.convex_parts)
        object.__setattr__(self, "convex_parts", parts)
        grasps = _frozen_array(self.grasps, np.float64)
        if grasps.ndim != 3 or grasps.shape[1:] != (4, 4):
            raise InvalidInputError(
                f"grasps must be (N, 4, 4) TCP poses, got shape {grasps.shape}."
            )
        object.__setattr__(self, "grasps", grasps)
        object.__setattr__(self, "grasp_widths", _frozen_array(self.grasp_widths, np.float64))
        shelf = _frozen_array(self.shelf_grasps, np.float64).reshape(-1, 4, 4)
        shelf.setflags(write=False)
        object.__setattr__(self, "shelf_grasps", shelf)
        widths = _frozen_array(self.shelf_grasp_widths, np.float64)
        if len(widths) != len(shelf):
            raise InvalidInputError(
                f"{len(shelf)} shelf grasps but {len(widths)} widths; they come in pairs."
            )
        object.__setattr__(self, "shelf_grasp_widths", widths)

    def vertical_extent(self, rotation: np.ndarray) -> tuple[float, float]:
        """How far the mesh reaches below and above its origin when turned by ``rotation``."""
        heights = self.vertices @ np.asarray(rotation)[2]
        return float(-heights.min()), float(heights.max())


ObjectGeometry = BoxGeometry | MeshGeometry


@dataclass(frozen=True)
class RobotState:
    """The arm's kinematics as planners need it.

    ``q`` holds the seven arm joints in ``joint_names`` order; ``finger_q`` the two finger
    joints (metres of travel each, 0 closed). ``urdf_path`` is the very URDF the MuJoCo model
    was built from, so Pinocchio (or any URDF tool) reproduces the same kinematics.
    ``eef_frame`` names the URDF frame whose pose is ``eef_pose``.
    """

    joint_names: tuple[str, ...]
    q: np.ndarray
    finger_q: np.ndarray
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    velocity_limits: np.ndarray
    base_pose: Pose
    eef_pose: Pose
    eef_frame: str
    urdf_path: Path

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        for name in ("q", "joint_lower", "joint_upper", "velocity_limits"):
            object.__setattr__(self, name, _frozen(getattr(self, name), (n,)))
        object.__setattr__(self, "finger_q", _frozen(self.finger_q, (2,)))


@dataclass(frozen=True)
class MovableObject:
    """A free object the robot may pick up."""

    name: str
    pose: Pose
    geometry: ObjectGeometry
    mass: float


@dataclass(frozen=True)
class Surface:
    """A static box whose top face supports objects (table, platforms, shelf rungs).

    ``pose`` is the box centre; the support plane is at ``top_z``. ``clearance_above`` is
    the free height over the top face up to the next board (None: open above), where a
    hand from above cannot enter; ``support_group`` names supports that exclude one
    another (an object on one rung of a shelf touches no other).
    """

    name: str
    pose: Pose
    half_extents: np.ndarray
    clearance_above: float | None = None
    support_group: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "half_extents", _frozen(self.half_extents, (3,)))

    @property
    def top_z(self) -> float:
        return float(self.pose.position[2] + self.half_extents[2])


@dataclass(frozen=True)
class WorldState:
    """Everything a planner may know about the scene, with the goal as symbolic facts."""

    task: str
    robot: RobotState
    objects: tuple[MovableObject, ...]
    surfaces: tuple[Surface, ...]
    goal: tuple[Fact, ...]
    held_object: str | None = None

    def object(self, name: str) -> MovableObject:
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise UnknownNameError(
            f"No movable object {name!r}; have {[o.name for o in self.objects]}."
        )

    def surface(self, name: str) -> Surface:
        for surface in self.surfaces:
            if surface.name == name:
                return surface
        raise UnknownNameError(f"No surface {name!r}; have {[s.name for s in self.surfaces]}.")
