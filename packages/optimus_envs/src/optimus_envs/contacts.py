"""Contact queries on a live MuJoCo simulation, shared by the success predicates and the
grasp validation."""

from __future__ import annotations

import mujoco
import numpy as np

# Contacts at most this far apart (m) count as touching: MuJoCo reports contacts slightly
# before penetration (within the geoms' margin).
TOUCH_DISTANCE = 1e-3


def _contact_geoms(data: mujoco.MjData) -> np.ndarray:
    return np.asarray(data.contact.geom[: data.ncon]).reshape(-1, 2)


def in_contact(data: mujoco.MjData, geoms_a: np.ndarray, geoms_b: np.ndarray) -> bool:
    """Whether any geom of ``geoms_a`` touches any geom of ``geoms_b`` (penetration or touch)."""
    pairs = _contact_geoms(data)
    if pairs.size == 0:
        return False
    dist = np.asarray(data.contact.dist[: data.ncon])
    touching = dist <= TOUCH_DISTANCE
    a0, a1 = np.isin(pairs[:, 0], geoms_a), np.isin(pairs[:, 1], geoms_a)
    b0, b1 = np.isin(pairs[:, 0], geoms_b), np.isin(pairs[:, 1], geoms_b)
    return bool(np.any(touching & ((a0 & b1) | (a1 & b0))))
