"""Collision checks of robot configurations in a private :class:`CollisionWorld`.

Only contacts that involve the robot or the held object matter; objects resting on each
other or on the table are the scene, not collisions. The held object is attached to the
hand so it moves with every configuration checked, and its contacts with the fingers are
allowed (it is between them).
"""

from __future__ import annotations

from collections.abc import Iterable
from itertools import pairwise

import numpy as np

from optimus_envs.collision_world import CollisionWorld
from optimus_envs.robot.panda import FINGER_BODIES, HAND_BODY

GRASP_CONTACT_BODIES = (*FINGER_BODIES, HAND_BODY)


class CollisionChecker:
    """Validity of arm configurations for one scene state."""

    def __init__(
        self,
        world: CollisionWorld,
        held_object: str | None = None,
        allowed: Iterable[tuple[str, str]] = (),
        tolerance: float = 1e-4,
    ) -> None:
        self.world = world
        self.held_object = held_object
        involved = list(world.robot_entities)
        extra_allowed = list(allowed)
        if held_object is not None:
            involved.append(held_object)
            extra_allowed += [(held_object, body) for body in GRASP_CONTACT_BODIES]
        self._involving = world.entity_ids(involved)
        self._allowed = tuple(extra_allowed)
        self.tolerance = tolerance
        self.checks = 0

    def valid(self, q: np.ndarray) -> bool:
        self.checks += 1
        self.world.set_arm_q(q)
        return not self.world.in_collision(self._allowed, self.tolerance, self._involving)

    def segment_valid(self, q_a: np.ndarray, q_b: np.ndarray, resolution: float = 0.01) -> bool:
        """Dense check of the straight joint-space segment, ``resolution`` rad apart."""
        steps = max(1, int(np.ceil(np.abs(q_b - q_a).max() / resolution)))
        return all(self.valid(q_a + (q_b - q_a) * (i / steps)) for i in range(steps + 1))

    def path_valid(self, path: list[np.ndarray], resolution: float = 0.01) -> bool:
        return all(self.segment_valid(a, b, resolution) for a, b in pairwise(path))
