"""The anytime, cost-minimizing TAMP solver (PDDLStream's adaptive/focused algorithm).

Each iteration

1. builds the optimistic problem (real objects plus one placeholder per stream
   instance), with the recorded stream failures as cost penalties or disabled streams;
2. searches it for the cheapest skeleton, bounded by the best plan found so far;
3. binds the skeleton's placeholders along the plan (retries and backtracking);
4. on success keeps the plan if it is cheaper, on failure records which stream instances
   failed.

It stops when the budget is spent, when no skeleton can beat the best plan, or when
``patience`` successive bindings no longer improve it. The best plan is then smoothed and
time-parameterised. Termination depends on counts, not on the clock, except for the
budget, so a seed reproduces the same plan unless the budget or a per-call time cap cuts in.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from optimus_envs.planning import CollisionWorld, WorldState
from optimus_tamp.geometry.collision import CollisionChecker
from optimus_tamp.geometry.grasps import Grasp
from optimus_tamp.geometry.timing import retime, smooth_and_retime
from optimus_tamp.planner.binding import BindingResult, SkeletonBinder
from optimus_tamp.planner.config import SolverConfig
from optimus_tamp.planner.optimistic import (
    HELD_GRASP,
    FailureMemory,
    OptimisticProblemBuilder,
    find_initial_support,
    initial_pose_name,
)
from optimus_tamp.planner.results import (
    FailureReason,
    PlanFailure,
    PlanResult,
    PlanSegment,
    PlanStats,
    SegmentKind,
    TampPlan,
)
from optimus_tamp.planner.scene import PlanningScene, SceneState
from optimus_tamp.symbolic.domain import Domain, load_domain
from optimus_tamp.symbolic.grounding import COST_SCALE, ground_task
from optimus_tamp.symbolic.search import astar


@dataclass
class _Progress:
    iterations: int = 0
    bindings: int = 0
    expansions: int = 0
    history: tuple[float, ...] = ()

    def stats(self, started: float) -> PlanStats:
        return PlanStats(
            time.perf_counter() - started,
            self.iterations,
            self.bindings,
            self.expansions,
            self.history,
        )


class TampSolver:
    """Plans in the scene of one env; reusable across episodes of that env."""

    def __init__(
        self,
        collision_world: CollisionWorld,
        config: SolverConfig | None = None,
        domain: Domain | None = None,
    ) -> None:
        self.collision_world = collision_world
        self.config = config or SolverConfig()
        self.domain = domain or load_domain()

    def solve(
        self,
        world: WorldState,
        budget_s: float | None = None,
        seed: int = 0,
        ik_seed: np.ndarray | None = None,
    ) -> PlanResult:
        """Plan from ``world`` to its goal within ``budget_s`` seconds (default: the
        config's budget for this many objects, :meth:`SolverConfig.budget_for`).

        ``ik_seed`` is the configuration IK starts from and stays close to (the episode's
        initial configuration); it defaults to the robot's current one.
        """
        started = time.perf_counter()
        budget = self.config.budget_for(len(world.objects)) if budget_s is None else budget_s
        deadline = started + budget
        progress = _Progress()
        try:
            builder = OptimisticProblemBuilder(world)
        except ValueError as error:
            return PlanFailure(FailureReason.INVALID_PROBLEM, str(error), progress.stats(started))
        rng = np.random.default_rng(seed)
        scene = PlanningScene(world, self.collision_world)
        initial = self._initial_state(world)
        initial_values: dict[str, object] = {
            initial_pose_name(name): pose for name, pose in initial.object_poses.items()
        }
        if initial.held is not None:
            initial_values[HELD_GRASP] = initial.held[1]
        failures = FailureMemory()
        best: tuple[float, BindingResult] | None = None
        stale = 0
        last_reason = ""
        while progress.iterations < self.config.max_iterations:
            now = time.perf_counter()
            if now > deadline:
                break
            progress.iterations += 1
            problem = builder.build(failures)
            task = ground_task(self.domain, problem.problem)
            bound = None if best is None else int(best[0] * COST_SCALE)
            search_config = replace(self.config.search, time_limit_s=max(0.05, deadline - now))
            search = astar(task, search_config, cost_bound=bound)
            progress.expansions += search.expanded
            if search.plan is None:
                break  # nothing (cheaper) left to try
            binder = SkeletonBinder(
                scene,
                problem,
                initial,
                initial_values,
                ik_seed if ik_seed is not None else world.robot.q,
                self.config,
                rng,
            )
            # One binding may use only a share of what is left, so that what it learns
            # (penalties, blockers) can still steer another skeleton within the budget.
            remaining = deadline - time.perf_counter()
            share = max(1.0, self.config.binding.time_share * remaining)
            binding = binder.bind(search.plan, min(deadline, time.perf_counter() + share))
            progress.bindings += 1
            if binding.steps is None:
                last_reason = binding.reason
                for key in binding.failed:
                    failures.record(key)
                for blocker in binding.blockers:
                    failures.record_blocker(blocker)
                continue
            cost = binding.cost
            progress.history += (cost,)
            if best is None or cost < best[0] * (1 - self.config.min_improvement):
                best, stale = (cost, binding), 0
            else:
                stale += 1
                if stale >= self.config.patience:
                    break
        if best is None:
            stats = progress.stats(started)
            if time.perf_counter() > deadline:
                return PlanFailure(
                    FailureReason.TIMEOUT,
                    f"no plan within {budget:.1f} s; last binding failure: {last_reason or 'none'}",
                    stats,
                    self._failure_summary(failures),
                )
            if progress.bindings == 0:
                return PlanFailure(
                    FailureReason.NO_SKELETON,
                    f"the goal is unreachable in the symbolic domain (goal {list(world.goal)})",
                    stats,
                )
            return PlanFailure(
                FailureReason.BINDING_FAILED,
                f"every skeleton failed to bind; last: {last_reason}",
                stats,
                self._failure_summary(failures),
            )
        plan = self._finalise(best[1], scene, initial, rng, progress, started)
        if plan is None:
            return PlanFailure(
                FailureReason.BINDING_FAILED,
                "the best plan failed its re-check after time-parameterisation",
                progress.stats(started),
            )
        return plan

    @staticmethod
    def _failure_summary(failures: FailureMemory) -> dict[str, int]:
        return {"/".join(map(str, key)): count for key, count in failures.counts.items()}

    @staticmethod
    def _initial_state(world: WorldState) -> SceneState:
        poses = {o.name: o.pose.matrix() for o in world.objects}
        supports = {o.name: find_initial_support(world, o.name) for o in world.objects}
        held = None
        if world.held_object is not None:
            tcp = world.robot.eef_pose.matrix()
            relative = np.linalg.solve(poses[world.held_object], tcp)
            width = 2 * float(world.robot.finger_q.mean())
            held = (world.held_object, Grasp("held", relative, width))
        names = {o.name: initial_pose_name(o.name) for o in world.objects}
        return SceneState(poses, supports, names, held, world.robot.q.copy())

    def _finalise(
        self,
        binding: BindingResult,
        scene: PlanningScene,
        initial: SceneState,
        rng: np.random.Generator,
        progress: _Progress,
        started: float,
    ) -> TampPlan | None:
        """Smooth and time-parameterise the bound plan into executable segments."""
        assert binding.steps is not None
        dt = self.config.control_dt
        segments: list[PlanSegment] = []
        state = initial.copy()
        for bound in binding.steps:
            step = bound.step
            action = str(step.action)
            holding = state.held[0] if state.held else None
            world = scene.configure(state)
            motion = smooth_and_retime(
                bound.motion_path,
                CollisionChecker(world, holding),
                scene.velocity_limits,
                dt,
                rng,
                self.config.timing,
            )
            if motion is None:
                return None
            kind = SegmentKind.HOLDING_MOTION if holding else SegmentKind.FREE_MOTION
            segments.append(PlanSegment(kind, motion, holding is not None, holding, str(step.move)))
            approach = retime(
                bound.approach_path, scene.velocity_limits, dt, self.config.approach_timing
            )
            retreat = retime(
                bound.approach_path[::-1], scene.velocity_limits, dt, self.config.approach_timing
            )
            if step.kind == "pick":
                segments += [
                    PlanSegment(SegmentKind.APPROACH, approach, False, None, action),
                    PlanSegment(
                        SegmentKind.GRASP,
                        None,
                        True,
                        step.obj,
                        action,
                        bound.grasp.width,
                        bound.grasp.tcp_in_object.copy(),
                    ),
                    PlanSegment(SegmentKind.RETREAT, retreat, True, step.obj, action),
                ]
                state.held = (step.obj, bound.grasp)
            else:
                segments += [
                    PlanSegment(SegmentKind.APPROACH, approach, True, step.obj, action),
                    PlanSegment(SegmentKind.RELEASE, None, False, None, action),
                    PlanSegment(SegmentKind.RETREAT, retreat, False, None, action),
                ]
                state.held = None
                state.object_poses[step.obj] = bound.object_pose
            state.conf = bound.approach_path[0].copy()
        skeleton = tuple(
            str(a) for bound in binding.steps for a in (bound.step.move, bound.step.action) if a
        )
        return TampPlan(skeleton, tuple(segments), binding.cost, progress.stats(started))
