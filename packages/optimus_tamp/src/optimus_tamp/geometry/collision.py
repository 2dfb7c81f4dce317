"""Collision checks of robot configurations in a private :class:`CollisionWorld`.

Only contacts that involve the robot or the held object matter; objects resting on each
other or on the table are the scene, not collisions. The held object is attached to the
hand so it moves with every configuration checked, and its contacts with the fingers are
allowed (it is between them).
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache
from itertools import pairwise

import numpy as np

from optimus_envs.planning import FINGER_BODIES, HAND_BODY, CollisionWorld

GRASP_CONTACT_BODIES = (*FINGER_BODIES, HAND_BODY)
# Joint-space step of dense checks: 2 mrad moves a point 0.85 m from the base (the arm's
# reach) by 1.7 mm, so no obstacle thicker than that slips between two checks.
DENSE_RESOLUTION = 0.002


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
        count = len(world.entity_names)
        # Pairs that count: one side is the robot or the held object, and not allowed.
        relevant = np.zeros(count, dtype=bool)
        relevant[world.entity_ids(involved)] = True
        self._own = set(involved)
        self._counts = relevant[:, None] | relevant[None, :]
        # Supports known only to the planner (no geom in the scene) cannot collide anyway.
        known = set(world.entity_names)
        for a, b in extra_allowed:
            if a in known and b in known:
                i, j = world.entity_ids([a, b])
                self._counts[i, j] = self._counts[j, i] = False
        self.tolerance = tolerance
        self.checks = 0

    def valid(self, q: np.ndarray) -> bool:
        self.checks += 1
        self.world.set_arm_q(q)
        entity_a, entity_b, distance = self.world.contact_entities()
        colliding = (distance < -self.tolerance) & self._counts[entity_a, entity_b]
        return not colliding.any()

    def colliding_entities(self, q: np.ndarray) -> set[str]:
        """The obstacles the robot or the held object penetrates at ``q`` (robot links
        included only for self-collisions)."""
        self.world.set_arm_q(q)
        entity_a, entity_b, distance = self.world.contact_entities()
        colliding = (distance < -self.tolerance) & self._counts[entity_a, entity_b]
        names = self.world.entity_names
        hits: set[str] = set()
        for a, b in zip(entity_a[colliding], entity_b[colliding], strict=True):
            first, second = names[a], names[b]
            if first in self._own and second in self._own:
                hits |= {first, second}
            else:
                hits.add(second if first in self._own else first)
        return hits

    def first_collision(
        self, path: list[np.ndarray], resolution: float = DENSE_RESOLUTION
    ) -> set[str] | None:
        """What the first colliding configuration along ``path`` hits; None if it is free."""
        for a, b in pairwise(path):
            steps = max(1, int(np.ceil(np.abs(b - a).max() / resolution)))
            for i in range(steps + 1):
                q = a + (b - a) * (i / steps)
                if not self.valid(q):
                    return self.colliding_entities(q)
        return None

    def segment_valid(
        self, q_a: np.ndarray, q_b: np.ndarray, resolution: float = DENSE_RESOLUTION
    ) -> bool:
        """Dense check of the straight joint-space segment, ``resolution`` rad apart.

        The same samples as an end-to-end sweep, visited coarse to fine (the ends, the
        middle, the quarters, ...): a colliding segment usually fails within a few
        queries instead of after half of them, and a free one costs the same.
        """
        steps = max(1, int(np.ceil(np.abs(q_b - q_a).max() / resolution)))
        return all(self.valid(q_a + (q_b - q_a) * (i / steps)) for i in _coarse_to_fine(steps))

    def path_valid(self, path: list[np.ndarray], resolution: float = DENSE_RESOLUTION) -> bool:
        return all(self.segment_valid(a, b, resolution) for a, b in pairwise(path))


@lru_cache(maxsize=512)
def _coarse_to_fine(steps: int) -> tuple[int, ...]:
    """``0..steps``, each once, in van der Corput order: ends first, then bisections."""
    order = [0, steps]
    seen = {0, steps}
    stride = steps
    while stride > 1:
        half = stride // 2 if stride % 2 == 0 else (stride + 1) // 2
        for start in range(0, steps, stride):
            middle = min(start + half, steps)
            if middle not in seen:
                seen.add(middle)
                order.append(middle)
        stride = half
    order += [i for i in range(steps + 1) if i not in seen]
    return tuple(order)
