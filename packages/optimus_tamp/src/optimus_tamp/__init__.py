"""Optimus TAMP: a cost-minimizing task-and-motion planner and TAMP data generation.

- :class:`TampExpert` wraps an Optimus env and emits the plan's actions.
- :class:`TampSolver` plans from a :class:`optimus_envs.WorldState`.
- ``optimus-datagen`` (:mod:`optimus_tamp.datagen`) writes LeRobot datasets.
"""

# optimus_envs first: it selects headless EGL rendering, which MuJoCo reads when first
# imported (mink, imported by the expert, imports MuJoCo).
import optimus_envs  # noqa: F401, I001

from optimus_tamp.errors import ExpertFailure, OptimusTampError
from optimus_tamp.execution.expert import TampExpert
from optimus_tamp.planner.config import SolverConfig
from optimus_tamp.planner.results import FailureReason, PlanFailure, PlanResult, TampPlan
from optimus_tamp.planner.solver import TampSolver

__all__ = [
    "ExpertFailure",
    "FailureReason",
    "OptimusTampError",
    "PlanFailure",
    "PlanResult",
    "SolverConfig",
    "TampExpert",
    "TampPlan",
    "TampSolver",
    "solve",
]


def solve(world, collision_world, budget_s: float = 5.0, seed: int = 0) -> PlanResult:
    """Plan from ``world`` in ``collision_world`` (``env.unwrapped.collision_world()``)."""
    return TampSolver(collision_world).solve(world, budget_s, seed)
