"""Parallel-jaw grasps: for boxes from their symmetries, for meshes from their grasp sets.

A grasp is the TCP pose in the object frame. For each of the box's six faces the TCP
approaches along the inward normal (TCP +z), with the fingers closing along either of the
face's two axes, in both hand orientations: 24 grasps, of which the planner keeps those
that fit the gripper. Which are top-down and which side grasps depends on how the box
lies; :func:`rank_grasps` orders them for a given object pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimus_envs.planning import BoxGeometry, MeshGeometry, ObjectGeometry
from optimus_tamp.errors import InvalidInputError
from optimus_tamp.geometry.transforms import rotation_angle

MAX_OPENING = 0.08  # m between the Panda's fingers
FINGER_CLEARANCE = 0.01  # m of opening kept free around the object


@dataclass(frozen=True)
class Grasp:
    """TCP pose in the object frame, and the width the fingers close on."""

    name: str
    tcp_in_object: np.ndarray
    width: float


def box_grasps(half_extents: np.ndarray, depth_offset: float = 0.0) -> list[Grasp]:
    """All grasps of a box that fit between the fingers.

    ``depth_offset`` moves the TCP from the box centre towards the approached face, for
    boxes taller than the finger pads.
    """
    half_extents = np.asarray(half_extents, float)
    grasps = []
    for face_axis in range(3):
        for face_sign in (1.0, -1.0):
            approach = np.zeros(3)
            approach[face_axis] = -face_sign  # TCP +z points into the box
            for finger_axis in (a for a in range(3) if a != face_axis):
                width = 2 * half_extents[finger_axis]
                if width + FINGER_CLEARANCE > MAX_OPENING:
                    continue
                for flip in (1.0, -1.0):
                    closing = np.zeros(3)
                    closing[finger_axis] = flip
                    rotation = np.column_stack([np.cross(closing, approach), closing, approach])
                    transform = np.eye(4)
                    transform[:3, :3] = rotation
                    offset = min(depth_offset, half_extents[face_axis])
                    transform[:3, 3] = -approach * offset
                    face = f"{'+-'[face_sign < 0]}{'xyz'[face_axis]}"
                    fingers = f"{'+-'[flip < 0]}{'xyz'[finger_axis]}"
                    name = f"face{face}_fingers{fingers}"
                    grasps.append(Grasp(name, transform, width))
    return grasps


def mesh_grasps(geometry: MeshGeometry) -> list[Grasp]:
    """The object's validated grasp set (held in MuJoCo with the env's gripper)."""
    return [
        Grasp(f"{geometry.library_name}_grasp{i}", transform.copy(), float(width))
        for i, (transform, width) in enumerate(
            zip(geometry.grasps, geometry.grasp_widths, strict=True)
        )
    ]


def object_grasps(geometry: ObjectGeometry) -> list[Grasp]:
    """The grasp stream's candidates for one object, whatever its geometry."""
    if isinstance(geometry, BoxGeometry):
        return box_grasps(geometry.half_extents)
    if len(geometry.grasps) == 0:
        raise InvalidInputError(
            f"{geometry.library_name} has no validated grasps; rebuild its grasp set."
        )
    return mesh_grasps(geometry)


def rank_grasps(
    grasps: list[Grasp], object_pose: np.ndarray, reference_tcp: np.ndarray
) -> list[Grasp]:
    """Order grasps for an object pose: top-down first, then the least wrist rotation.

    ``reference_tcp`` is the TCP pose the robot starts from, so the preferred grasp is the
    one that turns the hand least (the paper's cost-minimizing bias).
    """

    def key(grasp: Grasp) -> tuple[float, float]:
        tcp = object_pose @ grasp.tcp_in_object
        downwardness = -tcp[2, 2]  # 1 for a TCP pointing straight down
        return (-round(downwardness, 3), rotation_angle(reference_tcp[:3, :3], tcp[:3, :3]))

    return sorted(grasps, key=key)
