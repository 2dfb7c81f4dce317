"""Antipodal grasp candidates on a mesh, ACRONYM-style.

A parallel-jaw grasp holds when the two finger contacts are *antipodal*: the line between
them lies inside both contacts' friction cones. We sample a surface point, cast a ray into
the material within the friction cone around its inward normal, and take the ray's exit
point as the second contact. A thin wall (a mug's rim) gives a pair a few millimetres
apart, one finger inside the cup: exactly the rim grasp. Around each contact axis the
hand may approach from any direction perpendicular to it; we keep the one closest to
straight down (what a table-top planner prefers) and a few random others.

With :class:`HorizontalApproach` (``AntipodalSettings.horizontal``) the sampler yields shelf
grasps instead: only contact pairs whose closing axis is within
``max_closing_tilt_deg`` of horizontal (a finger cannot go under an object standing on a
board), and for each the two horizontal approaches perpendicular to it, each tilted
downward by a random angle in [0, ``max_tilt_deg``] (the hand enters a shelf level or
pointing slightly down, never from above). The grasp must also fit between the boards
(:func:`fits_between_boards`): every point of the open hand and wrist
(:func:`~optimus_envs.objects.gripper_model.open_hand_points`) at least
``support_clearance`` above the object's base (z = 0, the board it stands on) and
``ceiling_margin`` below the board above it. With a level approach and a
level closing axis the wrist's 43.9 mm half-thickness binds, so the TCP is at least
10 + 43.9 = 53.9 mm above the base with the default clearance (and at most 280 - 40 - 43.9
= 196 mm). Tilting the approach down raises the wrist behind the TCP: at 15 degrees the
lowest point is a fingertip, 12.9 mm below the TCP, so the TCP may be down to 22.9 mm (and
the top of the wrist, 83.4 mm above it, limits it to 157 mm). Low objects (a sponge, a
magnet) get few or no shelf grasps: the hand is thicker than they are tall.

Candidates are only geometric; :mod:`optimus_envs.objects.grasp_validation` decides which
hold in MuJoCo.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from optimus_envs.objects.acronym import APPROACH_ANY, APPROACH_HORIZONTAL
from optimus_envs.objects.gripper_model import open_hand_points
from optimus_envs.objects.shelf import SHELF_CLEARANCE
from optimus_envs.robot.panda import FINGER_OPEN

# The Panda's finger pads end 9.4 mm beyond the TCP along the approach and are 8.8 mm
# wide either side of it (the fingertip collision boxes of the URDF's finger meshes).
FINGERTIP_BEYOND_TCP = 0.0094
PAD_HALF_WIDTH = 0.0088


@dataclass(frozen=True)
class HorizontalApproach:
    """The shelf approach mode: sideways closing, level (or slightly downward) approaches.

    Heights are relative to the object's base (z = 0 of its frame), where it stands.
    """

    max_closing_tilt_deg: float = 15.0  # closing axis from horizontal (the friction cone)
    max_tilt_deg: float = 15.0  # approach below horizontal: 0 (level) to this
    support_clearance: float = 0.01  # m from the open hand and wrist down to the support
    ceiling_height: float = SHELF_CLEARANCE  # m, the underside of the board above
    # m from the open hand and wrist up to that board: the validation's 3 cm lift inside
    # the shelf plus 1 cm, so the hand can raise the object off its board before leaving.
    ceiling_margin: float = 0.04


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
    # None: today's approach mode ("any": the most top-down one and random others). Left
    # out of the grasp cache key while None, so today's sets keep their key.
    horizontal: HorizontalApproach | None = None

    @property
    def approach_mode(self) -> str:
        return APPROACH_ANY if self.horizontal is None else APPROACH_HORIZONTAL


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


def _horizontal_approaches(
    closing: np.ndarray, mode: HorizontalApproach, rng: np.random.Generator
) -> list[np.ndarray]:
    """Both horizontal approaches perpendicular to ``closing``, each tilted down at random.

    Empty when ``closing`` is steeper than ``mode.max_closing_tilt_deg``.
    """
    if abs(closing[2]) > np.sin(np.deg2rad(mode.max_closing_tilt_deg)):
        return []
    level = np.cross(closing, [0.0, 0.0, 1.0])
    level /= np.linalg.norm(level)
    up = np.cross(level, closing)  # perpendicular to both, the most upward such direction
    up *= np.sign(up[2])
    options = []
    tilts = rng.uniform(0.0, np.deg2rad(mode.max_tilt_deg), 2)
    for side, tilt in zip((1.0, -1.0), tilts, strict=True):
        # Perpendicular to closing by construction; its drop is sin(tilt) * up_z <= sin(tilt).
        options.append(np.cos(tilt) * side * level - np.sin(tilt) * up)
    return options


def fits_between_boards(pose: np.ndarray, mode: HorizontalApproach) -> bool:
    """Whether the open hand and wrist at ``pose`` clear the support and the board above."""
    heights = open_hand_points(with_wrist=True) @ pose[2, :3] + pose[2, 3]
    return bool(
        heights.min() >= mode.support_clearance
        and heights.max() <= mode.ceiling_height - mode.ceiling_margin
    )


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
        if settings.horizontal is None:
            approaches = _approaches(direction, settings.random_approaches, rng)
        else:
            approaches = _horizontal_approaches(direction, settings.horizontal, rng)
        for approach in approaches:
            depth = rng.uniform(*settings.depth_range)
            pose = _tcp_pose(centre + approach * depth, direction, approach)
            if settings.horizontal is None:
                pose = _clear_of_table(pose, settings)
            elif not fits_between_boards(pose, settings.horizontal):
                pose = None
            if pose is not None:
                transforms.append(pose)
                widths.append(width)
    if not transforms:
        return GraspCandidates(np.zeros((0, 4, 4)), np.zeros(0))
    return GraspCandidates(np.array(transforms), np.array(widths))
