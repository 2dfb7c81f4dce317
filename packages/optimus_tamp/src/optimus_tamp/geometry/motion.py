"""Collision-free joint-space motions with OMPL's RRTConnect.

Only exact solutions count (an approximate one also reads as "solved" in OMPL). Each call
is capped both in validity checks (so that, seeded, it is reproducible) and in wall time
(so that it can never hang the solver). The path OMPL returns was checked at a coarse
resolution; it is re-checked densely before it is accepted.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from optimus_tamp.geometry.collision import CollisionChecker

ou.setLogLevel(ou.LOG_WARN)


@dataclass(frozen=True)
class MotionConfig:
    time_cap_s: float = 0.5
    max_checks: int = 30_000
    # OMPL's own edge check, as a fraction of the space's extent (about 0.04 rad here).
    coarse_resolution: float = 0.004
    dense_resolution: float = 0.01  # rad, for the final re-check
    simplify: bool = True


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
) -> MotionResult:
    """A collision-free path from ``start`` to ``goal``, or ``path=None`` with a reason."""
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
    deadline = began + config.time_cap_s
    limit = checks_before + config.max_checks
    setup.solve(
        ob.PlannerTerminationCondition(
            lambda: checker.checks > limit or time.perf_counter() > deadline
        )
    )
    if not setup.haveExactSolutionPath():
        return MotionResult(
            None,
            checker.checks - checks_before,
            time.perf_counter() - began,
            "RRTConnect found no exact path within its cap",
        )
    if config.simplify:
        setup.simplifySolution(0.05)
    solution = setup.getSolutionPath()
    path = [
        np.array([solution.getState(k)[i] for i in range(dof)])
        for k in range(solution.getStateCount())
    ]
    path[0], path[-1] = start.copy(), goal.copy()
    if not checker.path_valid(path, config.dense_resolution):
        return MotionResult(
            None,
            checker.checks - checks_before,
            time.perf_counter() - began,
            "path failed the dense re-check",
        )
    return MotionResult(path, checker.checks - checks_before, time.perf_counter() - began)
