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
HALF_TURN_ABOUT_APPROACH = np.diag([-1.0, -1.0, 1.0, 1.0])  # TCP x, y flipped; z kept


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


def side_grasps(geometry: ObjectGeometry) -> list[Grasp]:
    """The candidates for reaching an object under a board (a shelf rung): a mesh's shelf
    grasp set (horizontal approaches validated under a rung), or every box grasp (the
    ranking keeps the horizontal ones for the box's pose)."""
    if isinstance(geometry, BoxGeometry):
        return box_grasps(geometry.half_extents)
    grasps = []
    for i, (transform, width) in enumerate(
        zip(geometry.shelf_grasps, geometry.shelf_grasp_widths, strict=True)
    ):
        name = f"{geometry.library_name}_shelf_grasp{i}"
        grasps.append(Grasp(name, transform.copy(), float(width)))
        # The hand is symmetric under a half turn about its approach axis: the same
        # contacts, with the wrist on the other side, which may clear the rung above.
        grasps.append(Grasp(f"{name}_turned", transform @ HALF_TURN_ABOUT_APPROACH, float(width)))
    return grasps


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


def rank_side_grasps(
    grasps: list[Grasp],
    object_pose: np.ndarray,
    reference_tcp: np.ndarray,
    robot_base: np.ndarray,
    max_tilt_deg: float,
) -> list[Grasp]:
    """The horizontal grasps for an object pose, best first: the approach closest to
    straight away from the robot (a front approach keeps the arm clear of a shelf's side
    walls), then the least tilted, then the least wrist rotation, each in 10-degree bins.

    A grasp is horizontal when its approach (TCP +z) is within ``max_tilt_deg`` of the
    horizontal plane in the world.
    """
    outward = object_pose[:2, 3] - robot_base[:2]
    outward = outward / max(float(np.linalg.norm(outward)), 1e-9)
    limit = np.sin(np.deg2rad(max_tilt_deg))
    scored = []
    for grasp in grasps:
        tcp = object_pose @ grasp.tcp_in_object
        approach = tcp[:3, 2]
        if abs(approach[2]) > limit:
            continue
        horizontal = approach[:2] / max(float(np.linalg.norm(approach[:2])), 1e-9)
        off_front = np.degrees(np.arccos(np.clip(horizontal @ outward, -1.0, 1.0)))
        tilt = np.degrees(np.arcsin(min(abs(float(approach[2])), 1.0)))
        turn = np.degrees(rotation_angle(reference_tcp[:3, :3], tcp[:3, :3]))
        scored.append((round(off_front / 10), round(tilt / 10), turn, grasp))
    scored.sort(key=lambda item: item[:3])
    return [grasp for *_, grasp in scored]


def exit_distance(
    point_xy: np.ndarray, direction_xy: np.ndarray, support: np.ndarray, half_extents: np.ndarray
) -> float:
    """How far from ``point_xy`` backwards along ``direction_xy`` (a unit vector) the ray
    leaves the support box's footprint (``support`` its 4x4 pose)."""
    rotation = support[:2, :2]
    local = rotation.T @ (np.asarray(point_xy) - support[:2, 3])
    back = rotation.T @ -np.asarray(direction_xy)
    distances = []
    for axis in range(2):
        if abs(back[axis]) < 1e-9:
            continue
        bound = half_extents[axis] if back[axis] > 0 else -half_extents[axis]
        distances.append((bound - local[axis]) / back[axis])
    return max(0.0, min(distances)) if distances else 0.0
