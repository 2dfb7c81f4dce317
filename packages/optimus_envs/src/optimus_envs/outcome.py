"""Why an episode failed, named from the physical state: the evaluation's failure reasons.

A success rate says how often a policy fails, not how. :class:`OutcomeTracker` watches an
episode (which objects the fingers pinched, and where each was let go) and at its end
names the first goal fact that does not hold and what became of its object: never
grasped, still in the hand, let go over its support but fallen off it, dropped before
reaching it, fallen off the table, or put on its support without settling there. The
reasons come from the same predicates that judge success (``tasks/predicates``), so a
policy and the TAMP expert are diagnosed by one standard, and they are a small fixed
vocabulary per object so that counts over episodes add up.
"""

from __future__ import annotations

from dataclasses import dataclass

from optimus_envs.env import OptimusEnv
from optimus_envs.tasks.predicates import fact_holds, held_objects, over_support, touches
from optimus_envs.world_state import Fact


@dataclass(frozen=True)
class EpisodeOutcome:
    """How an episode ended: success, or the reason it failed and the goal facts unmet."""

    success: bool
    # None on success; otherwise e.g. "never grasped cube_1" (see OutcomeTracker.outcome).
    failure: str | None
    unmet_facts: tuple[Fact, ...]


class OutcomeTracker:
    """Records an episode's grasps and names its outcome from the final state.

    Call :meth:`observe` after ``reset`` and after every ``step``, then :meth:`outcome` at
    the end. Only the grasps need a history: which objects were ever pinched, and whether
    each was over its goal support when last let go. Everything else is read from the
    final state.
    """

    def __init__(self, env: OptimusEnv) -> None:
        self.env = env
        self._goal = env.task.goal()
        self._support = {fact[1]: fact[2] for fact in reversed(self._goal)}
        self._held: set[str] = set()
        self._ever_held: set[str] = set()
        self._let_go_over_support: dict[str, bool] = {}

    def observe(self) -> None:
        e = self.env
        held = set(held_objects(e.model, e.data, e.index))
        for obj in self._held - held:
            if obj in self._support:
                self._let_go_over_support[obj] = over_support(
                    e.model, e.data, e.index, obj, self._support[obj]
                )
        self._held = held
        self._ever_held |= held

    def holds_away_from_support(self) -> bool:
        """Whether the fingers pinch, as of the last :meth:`observe`, an object that has a
        goal support and is not over it: where an open command drops it short."""
        e = self.env
        return any(
            obj in self._support
            and not over_support(e.model, e.data, e.index, obj, self._support[obj])
            for obj in self._held
        )

    def outcome(self) -> EpisodeOutcome:
        """The episode's outcome. The failure reasons, checked in this order, are:

        - ``"not released"``: every goal fact holds, but the gripper still pinches an object;
        - ``"still holding X"``: a goal fact is unmet and the gripper pinches X;
        - ``"never grasped A"``: A, the object of the first unmet fact, was never pinched;
        - ``"A fell off the table"``: A's centre is below the table top;
        - ``"A not settled on B"``: A touches its support B but does not rest on it (tilted,
          off the footprint, too high or still moving);
        - ``"A fell off B"``: A was last let go with its centre over B, and lies elsewhere
          (a misaligned or too hasty place);
        - ``"dropped A before B"``: A was last let go away from B (it slipped, or the
          gripper opened early).
        """
        e = self.env
        unmet = tuple(f for f in self._goal if not fact_holds(e.model, e.data, e.index, f))
        held = held_objects(e.model, e.data, e.index)
        if not unmet:
            failure = "not released" if held else None
            return EpisodeOutcome(failure is None, failure, unmet)
        _, obj, support = unmet[0]
        if held:
            failure = f"still holding {held[0]}"
        elif obj not in self._ever_held:
            failure = f"never grasped {obj}"
        elif self._below_table(obj):
            failure = f"{obj} fell off the table"
        elif touches(e.model, e.data, e.index, obj, support):
            failure = f"{obj} not settled on {support}"
        elif self._let_go_over_support.get(obj, False):
            failure = f"{obj} fell off {support}"
        else:
            failure = f"dropped {obj} before {support}"
        return EpisodeOutcome(False, failure, unmet)

    def _below_table(self, obj: str) -> bool:
        e = self.env
        table = e.index.surface_geoms[0]  # every task lists the table first
        table_top = e.data.geom_xpos[table][2] + e.model.geom_size[table][2]
        body = e.index.object_bodies[e.index.object_slot(obj)]
        return bool(e.data.xpos[body][2] < table_top)
