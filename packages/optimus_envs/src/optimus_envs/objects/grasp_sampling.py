"""Antipodal grasp candidates on a mesh, ACRONYM-style.

A parallel-jaw grasp holds when the two finger contacts are *antipodal*: the line between
them lies inside both contacts' friction cones. We sample a surface point, cast a ray into
the material within the friction cone around its inward normal, and take the ray's exit
point as the second contact. A thin wall (a mug's rim) gives a pair a few millimetres
apart, one finger inside the cup: exactly the rim grasp. Around each contact axis the
hand may approach from any direction perpendicular to it; we keep the one closest to
straight down (what a table-top planner prefers) and a few random others.

Candidates are only geometric; :mod:`optimus_envs.objects.grasp_validation` decides which
hold in MuJoCo.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from optimus_envs.robot.panda import FINGER_OPEN

# The Panda's finger pads end 9.4 mm beyond the TCP along the approach and are 8.8 mm
# wide either side of it (the fingertip collision boxes of the URDF's finger meshes).
FINGERTIP_BEYOND_TCP = 0.0094
PAD_HALF_WIDTH = 0.0088


@dataclass(frozen=True)
class AntipodalSettings:
    """Geometry limits of the Panda hand and the sampling budget."""

    max_width: float = 2 * FINGER_OPEN - 0.006  # leave 3 mm either side of the object
    min_width: float = 0.003
    friction_cone_deg: float = 15.0
    random_approaches: int = 2  # besides the most top-down one, per contact pair
    depth_range: tuple[float, float] = (-0.004, 0.006)  # TCP beyond the contact centre (m)
    # Objects stand on a table at z = 0 of their frame: grasps from above are raised until
    # the fingertips clear it by this much, if the pads still cover the contacts then.
    table_clearance: float = 0.002
    max_raise: float = 0.008


@dataclass(frozen=True)
class GraspCandidates:
    """TCP poses (N, 4, 4) in the object frame and the contact width (N,) of each."""

    transforms: np.ndarray
    widths: np.ndarray

    def __len__(self) -> int:
        return len(self.widths)


def _perpendicular_basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    first = np.cross(axis, helper)
    first /= np.linalg.norm(first)
    return first, np.cross(axis, first)


def _random_in_cone(axis: np.ndarray, half_angle: float, rng: np.random.Generator) -> np.ndarray:
    first, second = _perpendicular_basis(axis)
    tilt = np.arccos(rng.uniform(np.cos(half_angle), 1.0))
    turn = rng.uniform(0.0, 2 * np.pi)
    direction = np.cos(tilt) * axis + np.sin(tilt) * (np.cos(turn) * first + np.sin(turn) * second)
    return direction / np.linalg.norm(direction)


def _tcp_pose(centre: np.ndarray, closing: np.ndarray, approach: np.ndarray) -> np.ndarray:
    """TCP frame: +z along the approach, fingers close along +-y."""
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(closing, approach), closing, approach])
    pose[:3, 3] = centre
    return pose


def _approaches(closing: np.ndarray, count: int, rng: np.random.Generator) -> list[np.ndarray]:
    """The most downward approach perpendicular to ``closing``, then ``count`` random ones."""
    down = np.array([0.0, 0.0, -1.0])
    projected = down - closing * (down @ closing)
    options = []
    if np.linalg.norm(projected) > 1e-3:
        options.append(projected / np.linalg.norm(projected))
    first, second = _perpendicular_basis(closing)
    for angle in rng.uniform(0.0, 2 * np.pi, size=count):
        options.append(np.cos(angle) * first + np.sin(angle) * second)
    return options


def _clear_of_table(pose: np.ndarray, settings: AntipodalSettings) -> np.ndarray | None:
    """Raise a grasp along its approach until the fingertips clear the table plane z = 0.

    A flat magnet is pinched at mid-height, which puts the pads' ends below the table; the
    same pinch a few millimetres higher still holds. Returns None if it cannot be raised
    enough (the pads would miss the contacts), the pose unchanged if it is clear already.
    """
    approach, sideways = pose[:3, 2], pose[:3, 0]
    lowest_tip = pose[2, 3] + approach[2] * FINGERTIP_BEYOND_TCP - abs(sideways[2]) * PAD_HALF_WIDTH
    missing = settings.table_clearance - lowest_tip
    if missing <= 0:
        return pose
    if approach[2] > -0.5:  # Not from above: raising along the approach does not help.
        return pose  # The physics check's table plane decides.
    raise_by = missing / -approach[2]
    if raise_by > settings.max_raise:
        return None
    raised = pose.copy()
    raised[:3, 3] -= approach * raise_by
    return raised


def sample_antipodal_grasps(
    mesh: trimesh.Trimesh,
    num_points: int,
    rng: np.random.Generator,
    settings: AntipodalSettings | None = None,
) -> GraspCandidates:
    """Grasp candidates from ``num_points`` surface samples (each gives 0 or more)."""
    settings = settings or AntipodalSettings()
    cone = np.deg2rad(settings.friction_cone_deg)
    points, faces = trimesh.sample.sample_surface(mesh, num_points, seed=rng)
    normals = mesh.face_normals[faces]
    directions = np.array([_random_in_cone(-n, cone, rng) for n in normals])
    origins = points + directions * 1e-5
    # All hits, not just the first: from the outside of a cup the first exit is the inner
    # face of its wall (a rim pinch); the far side of the cup is a later exit.
    locations, ray_index, hit_faces = mesh.ray.intersects_location(
        origins, directions, multiple_hits=True
    )
    transforms, widths = [], []
    for location, ray, face in zip(locations, ray_index, hit_faces, strict=True):
        direction = directions[ray]
        width = float(np.linalg.norm(location - points[ray]))
        if not settings.min_width <= width <= settings.max_width:
            continue
        exit_normal = mesh.face_normals[face]
        # Antipodal: the contact line lies in the exit point's friction cone too (which
        # also rejects the entry faces of inner walls, whose normals face the ray).
        if float(exit_normal @ direction) < np.cos(cone):
            continue
        centre = (points[ray] + location) / 2
        for approach in _approaches(direction, settings.random_approaches, rng):
            depth = rng.uniform(*settings.depth_range)
            pose = _tcp_pose(centre + approach * depth, direction, approach)
            pose = _clear_of_table(pose, settings)
            if pose is not None:
                transforms.append(pose)
                widths.append(width)
    if not transforms:
        return GraspCandidates(np.zeros((0, 4, 4)), np.zeros(0))
    return GraspCandidates(np.array(transforms), np.array(widths))
