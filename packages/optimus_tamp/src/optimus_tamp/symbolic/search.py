"""Our own forward search: (weighted) A* with lazy h_ff/h_add and preferred operators.

Why not an off-the-shelf planner: the TAMP solver calls the search dozens of times per
problem on tasks whose objects are optimistic stream outputs, with penalised action
costs and a cost bound from the best plan found so far. In-process search over bitmask
states avoids writing and parsing files per call, and lets the bound prune directly.

Search is *lazy* (Fast Downward style): a successor inherits its parent's heuristic value
and is evaluated only when expanded, and successors reached by helpful actions of the
parent's relaxed plan are expanded first among equals. Costs are integers.
"""

from __future__ import annotations

import heapq
import itertools
import time
from dataclasses import dataclass

from optimus_tamp.symbolic.grounding import GroundAction, GroundTask
from optimus_tamp.symbolic.heuristics import INFINITY, RelaxedHeuristic


@dataclass(frozen=True)
class SearchResult:
    plan: tuple[GroundAction, ...] | None
    cost: int | None
    expanded: int
    evaluated: int
    status: str  # "solved", "unsolvable", "bound", "limit"

    @property
    def solved(self) -> bool:
        return self.plan is not None


@dataclass(frozen=True)
class SearchConfig:
    heuristic: str = "ff"
    weight: float = 1.0  # 1 is A*; above 1 trades plan cost for search time
    max_expansions: int = 50_000
    time_limit_s: float = 5.0


def astar(
    task: GroundTask, config: SearchConfig | None = None, cost_bound: int | None = None
) -> SearchResult:
    """Find a plan with cost below ``cost_bound`` (if given), minimising f = g + w h."""
    config = config or SearchConfig()
    heuristic = RelaxedHeuristic(task, config.heuristic)
    deadline = time.perf_counter() + config.time_limit_s
    counter = itertools.count()
    # Node storage: state, g, parent node index, action index.
    states: list[int] = [task.init]
    g_values: list[int] = [0]
    parents: list[int] = [-1]
    via: list[int] = [-1]
    best_g: dict[int, int] = {}
    action_index = {id(a): i for i, a in enumerate(task.actions)}
    open_list: list[tuple[float, int, float, int, int]] = [(0.0, 0, 0.0, next(counter), 0)]
    expanded = evaluated = 0
    pruned_by_bound = False
    while open_list:
        if expanded >= config.max_expansions or time.perf_counter() > deadline:
            return SearchResult(None, None, expanded, evaluated, "limit")
        _, _, _, _, node = heapq.heappop(open_list)
        state, g = states[node], g_values[node]
        if best_g.get(state, INFINITY) <= g:
            continue
        best_g[state] = g
        if task.is_goal(state):
            return SearchResult(
                _extract(task, parents, via, node), g, expanded, evaluated, "solved"
            )
        value = heuristic(state)
        evaluated += 1
        if value.value == INFINITY:
            continue
        expanded += 1
        for action in task.applicable(state):
            g_next = g + action.cost
            if cost_bound is not None and g_next >= cost_bound:
                pruned_by_bound = True
                continue
            successor = task.successor(state, action)
            if best_g.get(successor, INFINITY) <= g_next:
                continue
            states.append(successor)
            g_values.append(g_next)
            parents.append(node)
            via.append(action_index[id(action)])
            preferred = 0 if action_index[id(action)] in value.helpful else 1
            f = g_next + config.weight * value.value
            heapq.heappush(open_list, (f, preferred, value.value, next(counter), len(states) - 1))
    return SearchResult(
        None, None, expanded, evaluated, "bound" if pruned_by_bound else "unsolvable"
    )


def _extract(
    task: GroundTask, parents: list[int], via: list[int], node: int
) -> tuple[GroundAction, ...]:
    plan = []
    while parents[node] >= 0:
        plan.append(task.actions[via[node]])
        node = parents[node]
    return tuple(reversed(plan))
