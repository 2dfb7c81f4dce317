"""Stable placements of an object on a support: a surface region or the top of a block.

A box keeps the face it rests on (it is carried upright) and turns about the vertical
only. On a block it is centred and its faces aligned with the block's; on a surface its
position is uniform over the top face, inset so the footprint stays on it.

A mesh object (the household library) is placed in one of its *stable poses*, those
trimesh finds by dropping the mesh's convex hull onto a plane: first in the orientation
it is carried in (it was picked from a stable pose, so turning it about the vertical keeps
it stable), then in the other stable poses, most probable first, each at a random yaw.
Which of them the held grasp can reach is for IK and collision checking to decide.
Objects are released ``clearance`` above the support and drop into contact.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import trimesh

from optimus_envs.planning import BoxGeometry, MeshGeometry, ObjectGeometry
from optimus_tamp.errors import InvalidInputError
from optimus_tamp.geometry.transforms import rotation_z

# Stable poses less likely than this (a mug balanced on its rim's edge) are not offered.
MIN_STABLE_PROBABILITY = 0.05

DEFAULT_CLEARANCE = 0.003


@dataclass(frozen=True)
class SupportGeometry:
    """A support's current pose and box half-extents, and whether it is a movable block."""

    name: str
    pose: np.ndarray
    half_extents: np.ndarray
    is_block: bool


def vertical_half_height(rotation: np.ndarray, half_extents: np.ndarray) -> float:
    return float(np.abs(rotation[2]) @ half_extents)


def box_yaw(rotation: np.ndarray) -> float:
    """Yaw of a box's first horizontal axis (the box may rest on any face)."""
    vertical = int(np.argmax(np.abs(rotation[2])))
    horizontal = next(a for a in range(3) if a != vertical)
    axis = rotation[:, horizontal]
    return float(np.arctan2(axis[1], axis[0]))


def _wrap_quarter(angle: float) -> float:
    """``angle`` modulo 90 degrees, in (-45, 45] degrees."""
    return float((angle + np.pi / 4) % (np.pi / 2) - np.pi / 4)


def top_face_z(support: SupportGeometry) -> float:
    return float(
        support.pose[2, 3] + vertical_half_height(support.pose[:3, :3], support.half_extents)
    )


def stable_rotations(geometry: MeshGeometry, count: int = 6) -> list[np.ndarray]:
    """Rotations of the mesh's most probable stable poses (trimesh), most probable first."""
    mesh = trimesh.Trimesh(np.asarray(geometry.vertices), np.asarray(geometry.faces))
    transforms, probabilities = trimesh.poses.compute_stable_poses(mesh, n_samples=1)
    order = np.argsort(-np.asarray(probabilities))
    return [
        np.asarray(transforms[i])[:3, :3]
        for i in order[:count]
        if probabilities[i] >= MIN_STABLE_PROBABILITY
    ]


def _footprint_yaw(rotation: np.ndarray) -> float:
    """Yaw of the object frame's x axis (the mesh's bounding-box axes) seen from above."""
    axis = rotation[:, 0] if abs(rotation[2, 0]) < 0.9 else rotation[:, 1]
    return float(np.arctan2(axis[1], axis[0]))


def _footprint(rotation: np.ndarray, geometry: ObjectGeometry) -> float:
    if isinstance(geometry, BoxGeometry):
        return float(np.hypot(*np.sort(geometry.half_extents)[1:]))
    turned = geometry.vertices @ rotation.T
    return float(np.hypot(turned[:, 0], turned[:, 1]).max())


def placement_poses(
    object_rotation: np.ndarray,
    geometry: ObjectGeometry,
    support: SupportGeometry,
    rng: np.random.Generator,
    count: int,
    clearance: float = DEFAULT_CLEARANCE,
    margin: float = 0.01,
    other_stable_rotations: list[np.ndarray] | None = None,
) -> Iterator[np.ndarray]:
    """Up to ``count`` candidate object poses (4x4) resting on ``support``.

    ``object_rotation`` is the object's current (upright) orientation; candidates turn it
    about the vertical, least turn first. For meshes, ``other_stable_rotations`` (from
    :func:`stable_rotations`) are offered after the first half of the candidates.
    """
    support_rotation = support.pose[:3, :3]
    if support.is_block:
        if not isinstance(geometry, BoxGeometry):
            raise InvalidInputError("Only blocks are placed on blocks.")
        z = top_face_z(support) + geometry.vertical_extent(object_rotation)[0] + clearance
        object_yaw = box_yaw(object_rotation)
        aligned = _wrap_quarter(box_yaw(support_rotation) - object_yaw)
        turns = sorted({aligned + k * np.pi / 2 for k in range(-1, 3)}, key=abs)
        for turn in turns[:count]:
            yield _pose(turn, object_rotation, support.pose[:3, 3], z)
        return
    vertical = int(np.argmax(np.abs(support_rotation[2])))
    axes = [a for a in range(3) if a != vertical]
    others = list(other_stable_rotations or [])
    is_box = isinstance(geometry, BoxGeometry)
    for index in range(count):
        rotation = object_rotation
        if not is_box and others and index >= max(1, count // 2):
            rotation = others[(index - max(1, count // 2)) % len(others)]
        # A footprint does not change with the yaw, so it is known before the yaw is drawn
        # (position first, then yaw: the draw order boxes have always used).
        inset = [support.half_extents[a] - _footprint(rotation, geometry) - margin for a in axes]
        if min(inset) <= 0:
            offset = np.zeros(3)
        else:
            u, v = (rng.uniform(-i, i) for i in inset)
            offset = support_rotation[:, axes[0]] * u + support_rotation[:, axes[1]] * v
        if index == 0:
            turn = 0.0
        elif is_box:
            turn = float(rng.uniform(-np.pi / 4, np.pi / 4))
        elif index % 2 == 1:
            # Half the mesh candidates line the object's footprint up with the support's
            # edges: a 17 cm loaf fits an 18 cm bin only nearly aligned with its walls.
            aligned = box_yaw(support_rotation) - _footprint_yaw(rotation)
            turn = float(_wrap_quarter(aligned) + rng.integers(4) * np.pi / 2)
        else:
            turn = float(rng.uniform(-np.pi, np.pi))
        z = top_face_z(support) + geometry.vertical_extent(rotation)[0] + clearance
        yield _pose(turn, rotation, support.pose[:3, 3] + offset, z)


def _pose(turn: float, rotation: np.ndarray, centre: np.ndarray, z: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rotation_z(turn) @ rotation
    pose[:3, 3] = [centre[0], centre[1], z]
    return pose
