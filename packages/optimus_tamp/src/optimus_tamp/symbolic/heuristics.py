"""Delete-relaxation heuristics over a :class:`GroundTask`: h_add and h_ff.

Both run one generalised Dijkstra over facts (Bonet and Geffner's h_add). h_ff then
extracts a relaxed plan from the best supporters (Hoffmann's FF) and sums its action
costs; its applicable actions are the *helpful* (preferred) actions for the search.
Derived rules take part as zero-cost relaxed actions; negative conditions are relaxed
away, as usual.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

from optimus_tamp.errors import InvalidInputError
from optimus_tamp.symbolic.grounding import GroundTask

INFINITY = float("inf")


@dataclass(frozen=True)
class HeuristicValue:
    value: float
    helpful: frozenset[int]  # indices into task.actions


class RelaxedHeuristic:
    """h_add (``kind="add"``) or h_ff (``kind="ff"``) for one grounded task."""

    def __init__(self, task: GroundTask, kind: str = "ff") -> None:
        if kind not in ("add", "ff"):
            raise InvalidInputError(f"Unknown heuristic {kind!r}; use 'add' or 'ff'.")
        self.kind = kind
        self.task = task
        # Relaxed operators: actions first, then derived rules (cost 0, no index).
        self._pre: list[tuple[int, ...]] = []
        self._add: list[tuple[int, ...]] = []
        self._cost: list[int] = []
        self._action_index: list[int] = []
        for i, action in enumerate(task.actions):
            self._pre.append(action.pre_facts)
            self._add.append(action.add_facts)
            self._cost.append(action.cost)
            self._action_index.append(i)
        for rules in task.strata:
            for rule in rules:
                self._pre.append(rule.pos_facts)
                self._add.append((rule.head,))
                self._cost.append(0)
                self._action_index.append(-1)
        self._consumers: list[list[int]] = [[] for _ in task.facts]
        for op, pre in enumerate(self._pre):
            for fact in pre:
                self._consumers[fact].append(op)
        self._no_pre = [op for op, pre in enumerate(self._pre) if not pre]
        self._goal_facts = [i for i in range(len(task.facts)) if task.goal_mask >> i & 1]

    def __call__(self, state: int) -> HeuristicValue:
        n_facts = len(self.task.facts)
        cost = [INFINITY] * n_facts
        supporter = [-1] * n_facts
        unsatisfied = [len(p) for p in self._pre]
        op_cost = [0.0] * len(self._pre)
        queue: list[tuple[float, int]] = []
        for fact in range(n_facts):
            if state >> fact & 1:
                cost[fact] = 0.0
                queue.append((0.0, fact))
        heapq.heapify(queue)

        def fire(op: int) -> None:
            total = op_cost[op] + self._cost[op]
            for fact in self._add[op]:
                if total < cost[fact]:
                    cost[fact] = total
                    supporter[fact] = op
                    heapq.heappush(queue, (total, fact))

        for op in self._no_pre:
            fire(op)
        goals_left = sum(1 for g in self._goal_facts if cost[g] == INFINITY)
        while queue and goals_left:
            value, fact = heapq.heappop(queue)
            if value > cost[fact]:
                continue
            if fact in self._goal_set and not state >> fact & 1:
                goals_left -= 1
            for op in self._consumers[fact]:
                op_cost[op] += value
                unsatisfied[op] -= 1
                if unsatisfied[op] == 0:
                    fire(op)
        if any(cost[g] == INFINITY for g in self._goal_facts):
            return HeuristicValue(INFINITY, frozenset())
        if self.kind == "add":
            return HeuristicValue(sum(cost[g] for g in self._goal_facts), frozenset())
        return self._relaxed_plan(state, supporter)

    @property
    def _goal_set(self) -> frozenset[int]:
        cached = self.__dict__.get("_goal_set_cache")
        if cached is None:
            cached = frozenset(self._goal_facts)
            self.__dict__["_goal_set_cache"] = cached
        return cached

    def _relaxed_plan(self, state: int, supporter: list[int]) -> HeuristicValue:
        marked: set[int] = set()
        stack = [g for g in self._goal_facts if not state >> g & 1]
        seen_facts: set[int] = set()
        while stack:
            fact = stack.pop()
            if fact in seen_facts or state >> fact & 1:
                continue
            seen_facts.add(fact)
            op = supporter[fact]
            if op < 0 or op in marked:
                continue
            marked.add(op)
            stack.extend(self._pre[op])
        value = sum(self._cost[op] for op in marked)
        # Count each relaxed step at least once so zero-cost moves still guide the search.
        value += sum(1 for op in marked if self._action_index[op] >= 0)
        helpful = frozenset(
            self._action_index[op]
            for op in marked
            if self._action_index[op] >= 0 and all(state >> f & 1 for f in self._pre[op])
        )
        return HeuristicValue(value, helpful)
