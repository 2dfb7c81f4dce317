"""The layout of ``environment_state``: object poses, then the offsets a policy acts on.

For ``n`` objects in ``task.objects`` order the vector holds, in this order:

1. per object, its position (3, m, world frame) and quaternion w x y z (4);
2. per object, its position relative to the TCP, ``p_i - p_tcp`` (3);
3. per pair ``i < j``, ``p_j - p_i`` (3).

Why the offsets, when they are linear in the poses: they follow robosuite's object
observations (``gripper_to_cubeA``, ``cubeA_to_cubeB``), which the paper's low-dim
policies were trained on, and they matter in practice. A policy that sees only absolute
poses must learn an exactly matched pair of weights to recover an offset from two
separately normalised positions, and the decisions that hinge on a small offset (release
the block over the tower, not 3 cm up the lift beside it) are a few frames per demo. A
Stack policy trained on absolute poses alone was still unsure of its grasp during the
lift (P(close) down to 0.8 on its own training frames) after 40K steps.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations

import numpy as np

POSE_DIM = 7
OFFSET_DIM = 3
POSE_FIELDS = ("x", "y", "z", "qw", "qx", "qy", "qz")
OFFSET_FIELDS = ("dx", "dy", "dz")


def object_state_dim(num_objects: int) -> int:
    """Length of ``environment_state`` for ``num_objects`` objects."""
    pairs = num_objects * (num_objects - 1) // 2
    return (POSE_DIM + OFFSET_DIM) * num_objects + OFFSET_DIM * pairs


def object_state_names(objects: Sequence[str]) -> list[str]:
    """One name per entry, e.g. ``cube_0_x``, ``cube_0_from_tcp_dx``, ``cube_1_from_cube_0_dz``."""
    names = [f"{o}_{f}" for o in objects for f in POSE_FIELDS]
    names += [f"{o}_from_tcp_{f}" for o in objects for f in OFFSET_FIELDS]
    names += [f"{b}_from_{a}_{f}" for a, b in combinations(objects, 2) for f in OFFSET_FIELDS]
    return names


def object_state(positions: np.ndarray, quaternions: np.ndarray, tcp: np.ndarray) -> np.ndarray:
    """The ``environment_state`` vector (float64) from ``(n, 3)`` positions, ``(n, 4)``
    quaternions and the ``(3,)`` TCP position."""
    positions = np.asarray(positions, np.float64)
    quaternions = np.asarray(quaternions, np.float64)
    if (
        positions.ndim != 2
        or positions.shape[1] != 3
        or quaternions.shape
        != (
            len(positions),
            4,
        )
    ):
        raise ValueError(
            f"Expected (n, 3) positions and (n, 4) quaternions, got {positions.shape} and "
            f"{quaternions.shape}."
        )
    poses = np.concatenate([positions, quaternions], axis=1).ravel()
    from_tcp = (positions - np.asarray(tcp, np.float64)).ravel()
    pairs = [positions[j] - positions[i] for i, j in combinations(range(len(positions)), 2)]
    return np.concatenate([poses, from_tcp, *pairs])


def object_state_bounds(num_objects: int, room_half_size: float) -> tuple[np.ndarray, np.ndarray]:
    """Finite bounds: positions within the room, unit quaternions, offsets across it."""
    pose_high = np.tile([room_half_size] * 3 + [1.0] * 4, num_objects)
    pairs = num_objects * (num_objects - 1) // 2
    offset_high = np.full(OFFSET_DIM * (num_objects + pairs), 2 * room_half_size)
    high = np.concatenate([pose_high, offset_high])
    return -high, high
