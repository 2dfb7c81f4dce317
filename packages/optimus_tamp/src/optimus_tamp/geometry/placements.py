"""Stable placements of a box on a support: a surface region or the top of another box.

A placement keeps the face the object rests on (it is carried upright) and turns it
about the vertical only. On a block the object is centred and its faces aligned with the
block's; on a surface its position is uniform over the top face, inset so the footprint
stays on it. Objects are released ``clearance`` above the support and drop into contact.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from optimus_tamp.geometry.transforms import rotation_z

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


def placement_poses(
    object_rotation: np.ndarray,
    object_half_extents: np.ndarray,
    support: SupportGeometry,
    rng: np.random.Generator,
    count: int,
    clearance: float = DEFAULT_CLEARANCE,
    margin: float = 0.01,
) -> Iterator[np.ndarray]:
    """Up to ``count`` candidate object poses (4x4) resting on ``support``.

    ``object_rotation`` is the object's current (upright) orientation; candidates only turn
    it about the vertical, least turn first.
    """
    height = vertical_half_height(object_rotation, object_half_extents)
    z = top_face_z(support) + height + clearance
    support_rotation = support.pose[:3, :3]
    vertical = int(np.argmax(np.abs(support_rotation[2])))
    axes = [a for a in range(3) if a != vertical]
    footprint = float(np.hypot(*np.sort(object_half_extents)[1:]))
    object_yaw = box_yaw(object_rotation)
    if support.is_block:
        aligned = _wrap_quarter(box_yaw(support_rotation) - object_yaw)
        turns = sorted({aligned + k * np.pi / 2 for k in range(-1, 3)}, key=abs)
        for turn in turns[:count]:
            yield _pose(turn, object_rotation, support.pose[:3, 3], z)
        return
    inset = [support.half_extents[a] - footprint - margin for a in axes]
    for index in range(count):
        if min(inset) <= 0:
            offset = np.zeros(3)
        else:
            u, v = (rng.uniform(-i, i) for i in inset)
            offset = support_rotation[:, axes[0]] * u + support_rotation[:, axes[1]] * v
        turn = 0.0 if index == 0 else float(rng.uniform(-np.pi / 4, np.pi / 4))
        yield _pose(turn, object_rotation, support.pose[:3, 3] + offset, z)


def _pose(turn: float, rotation: np.ndarray, centre: np.ndarray, z: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rotation_z(turn) @ rotation
    pose[:3, 3] = [centre[0], centre[1], z]
    return pose
