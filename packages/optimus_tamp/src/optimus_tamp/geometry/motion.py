"""Collision-free joint-space motions with OMPL's RRTConnect.

Only exact solutions count (an approximate one also reads as "solved" in OMPL). Each call
is capped in validity checks, so that a seed reproduces its path on any machine, and, as
a safety net, in wall time, so that it can never hang the solver. The path OMPL returns
was checked at a coarse resolution; it is re-checked densely before it is accepted.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from optimus_tamp.geometry.collision import DENSE_RESOLUTION, CollisionChecker

ou.setLogLevel(ou.LOG_WARN)


@dataclass(frozen=True)
class MotionConfig:
    max_checks: int = 20_000  # about 0.45 s of checking here
    time_cap_s: float = 2.0  # safety net
    # OMPL's own edge check, as a fraction of the space's extent (about 0.01 rad here).
    coarse_resolution: float = 0.00075
    attempts: int = 3  # fresh RRTConnect runs when a path fails the dense re-check
    dense_resolution: float = DENSE_RESOLUTION  # rad, for the final re-check
    simplify: bool = True
    # OMPL's simplifier stops after this many extra collision checks. A budget in checks,
    # not seconds (our old 0.05 s), keeps the path a function of the seed on a loaded
    # machine; on the blocked-motion test case it converged within about 7,300.
    simplify_checks: int = 10_000


@dataclass(frozen=True)
class MotionResult:
    path: list[np.ndarray] | None
    checks: int
    time_s: float
    reason: str = ""


def _seed_ompl(seed: int) -> None:
    # OMPL seeds every planner it creates afterwards from this; it logs a misleading error
    # when some RNG already exists, so silence it for the call.
    ou.noOutputHandler()
    try:
        ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)
    finally:
        ou.restorePreviousOutputHandler()


def plan_motion(
    checker: CollisionChecker,
    start: np.ndarray,
    goal: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    seed: int,
    config: MotionConfig | None = None,
    deadline: float | None = None,
) -> MotionResult:
    """A collision-free path from ``start`` to ``goal``, or ``path=None`` with a reason.

    ``deadline`` (a ``time.perf_counter()`` value) is the caller's: the solver passes its
    binding's, so that a motion search cannot outlast the planning budget. Before it,
    the search stops on its collision-check budget, which keeps a path a function of the
    seed however loaded the machine is.
    """
    config = config or MotionConfig()
    began = time.perf_counter()
    checks_before = checker.checks
    if not checker.valid(start):
        return MotionResult(None, 1, 0.0, "start configuration in collision")
    if not checker.valid(goal):
        return MotionResult(None, 2, 0.0, "goal configuration in collision")
    if checker.segment_valid(start, goal, config.dense_resolution):
        return MotionResult(
            [start.copy(), goal.copy()], checker.checks - checks_before, time.perf_counter() - began
        )

    deadline = min(began + config.time_cap_s, deadline if deadline is not None else float("inf"))
    limit = checks_before + config.max_checks
    reason = ""
    for attempt in range(config.attempts):
        path, reason = _rrt_connect(
            checker,
            start,
            goal,
            lower,
            upper,
            seed + attempt,
            config,
            lambda: checker.checks > limit or time.perf_counter() > deadline,
        )
        if path is not None:
            return MotionResult(path, checker.checks - checks_before, time.perf_counter() - began)
        if checker.checks > limit or time.perf_counter() > deadline:
            break
    return MotionResult(None, checker.checks - checks_before, time.perf_counter() - began, reason)


def _rrt_connect(
    checker: CollisionChecker,
    start: np.ndarray,
    goal: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    seed: int,
    config: MotionConfig,
    should_stop: Callable[[], bool],
) -> tuple[list[np.ndarray] | None, str]:
    _seed_ompl(seed)
    dof = len(lower)
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for i in range(dof):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    q = np.empty(dof)

    def is_valid(state) -> bool:
        for i in range(dof):
            q[i] = state[i]
        return bool(checker.valid(q))

    setup.setStateValidityChecker(is_valid)
    setup.getSpaceInformation().setStateValidityCheckingResolution(config.coarse_resolution)
    start_state, goal_state = space.allocState(), space.allocState()
    for i in range(dof):
        start_state[i] = float(start[i])
        goal_state[i] = float(goal[i])
    setup.setStartAndGoalStates(start_state, goal_state)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    setup.solve(ob.PlannerTerminationCondition(should_stop))
    if not setup.haveExactSolutionPath():
        return None, "RRTConnect found no exact path within its cap"
    if config.simplify:
        budget = checker.checks + config.simplify_checks
        setup.simplifySolution(
            ob.PlannerTerminationCondition(lambda: checker.checks > budget or should_stop())
        )
    solution = setup.getSolutionPath()
    path = [
        np.array([solution.getState(k)[i] for i in range(dof)])
        for k in range(solution.getStateCount())
    ]
    path[0], path[-1] = start.copy(), goal.copy()
    if not checker.path_valid(path, config.dense_resolution):
        return None, "path failed the dense re-check"
    return path, ""
