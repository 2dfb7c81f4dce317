"""The TAMP expert as a Gymnasium wrapper.

    env = TampExpert(gymnasium.make("Optimus/Stack-v0", obs_type="state"))
    obs, info = env.reset(seed=s)        # plans from env.unwrapped.oracle()
    while True:
        obs, r, terminated, truncated, info = env.step(env.expert_action())
        if terminated or truncated:
            break

The joint-space plan is replayed in the env's action space. In ``ee_delta_pose`` mode each
planned configuration becomes a TCP pose by forward kinematics and the action is the delta
from the controller's reference pose (so the reference follows the plan exactly); in
``joint_delta_position`` mode the action is the joint delta. The gripper is binary; grasps
and releases stall for ``stall_steps`` steps (the paper's ablation: 5).

The expert replans, at most ``max_replans`` times, when the TCP strays from the plan, when
a grasp does not hold, when the object has shifted in the hand by the end of the lift
(more than ``grasp_slip_tolerance`` or ``grasp_turn_tolerance_deg``: placing it as
planned would then put it somewhere else), or when the plan ends without success.
Replanning starts from the measured state, including where the object sits in the hand.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any

import gymnasium as gym
import mink
import numpy as np

from optimus_envs import recommended_plan_budget
from optimus_envs.planning import planning_env
from optimus_tamp.errors import ExpertFailure
from optimus_tamp.execution.schedule import ScheduledStep, schedule
from optimus_tamp.geometry.kinematics import PandaKinematics
from optimus_tamp.planner.config import SolverConfig
from optimus_tamp.planner.results import PlanFailure, SegmentKind, TampPlan
from optimus_tamp.planner.solver import TampSolver


@dataclass
class ExpertInfo:
    """What ``info["expert"]`` reports."""

    status: str = "idle"  # planning | executing | done | failed
    plan_time_s: float = 0.0  # summed over the initial plan and replans
    initial_plan_time_s: float = 0.0
    cost: float = float("nan")
    replans: int = 0
    skeleton: tuple[str, ...] = ()
    failure: str | None = None
    failure_reason: str | None = None  # a FailureReason value, or "replans_exhausted"
    compute_time_s: float = 0.0  # total expert computation spent in expert_action()
    actions: int = 0
    replan_reasons: list[str] = field(default_factory=list)


class TampExpert(gym.Wrapper):
    """Plans at reset with the TAMP solver and emits the plan's actions step by step."""

    def __init__(
        self,
        env: gym.Env,
        solver_config: SolverConfig | None = None,
        budget_s: float | None = None,
        stall_steps: int = 5,
        max_replans: int = 3,
        tracking_tolerance: float = 0.03,
        grasp_slip_tolerance: float = 0.01,
        grasp_turn_tolerance_deg: float = 5.0,
    ) -> None:
        super().__init__(env)
        self.planning = planning_env(env)
        recommended = recommended_plan_budget(env.spec.id) if env.spec is not None else None
        if solver_config is None and recommended is not None:
            # The env's registration knows its task needs a longer budget (Shelf).
            solver_config = SolverConfig(budget_s=recommended)
        self.solver_config = solver_config
        self.solver: TampSolver | None = None
        self._solver_model_token: int | None = None
        self.budget_s = budget_s
        self.stall_steps = stall_steps
        self.max_replans = max_replans
        self.tracking_tolerance = tracking_tolerance
        self.grasp_slip_tolerance = grasp_slip_tolerance
        self.grasp_turn_tolerance_deg = grasp_turn_tolerance_deg
        self.plan: TampPlan | None = None
        self.expert = ExpertInfo()
        self._steps: list[ScheduledStep] = []
        self._cursor = 0
        self._kinematics: PandaKinematics | None = None
        self._initial_q: np.ndarray | None = None
        self._plan_seed = 0

    # --- Gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        base = self.planning
        world = base.oracle()
        robot = world.robot
        if self.solver is None or self._solver_model_token != base.model_token:
            # The solver poses its private copy of the scene itself before every query. A
            # task with object variants switches models between episodes (PickPlace-72),
            # and the copy must be of the episode's model.
            self.solver = TampSolver(base.collision_world(), self.solver_config)
            self._solver_model_token = base.model_token
        if self._kinematics is None:
            self._kinematics = PandaKinematics.from_robot_state(robot)
        self._initial_q = robot.q.copy()
        self._plan_seed = int(seed) if seed is not None else int(base.np_random.integers(2**31))
        self.expert = ExpertInfo()
        self._replan(initial=True)
        info["expert"] = self.expert_info()
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self.expert.status == "executing" and not terminated:
            self._monitor()
        if terminated:
            self.expert.status = "done"
        info["expert"] = self.expert_info()
        return obs, reward, terminated, truncated, info

    def expert_info(self) -> dict[str, Any]:
        return asdict(self.expert)

    # --- actions --------------------------------------------------------------------------
    def expert_action(self) -> np.ndarray:
        """The action that follows the plan at this step."""
        if self.expert.status == "failed":
            raise ExpertFailure(f"The TAMP expert has no plan: {self.expert.failure}")
        started = time.perf_counter()
        base = self.planning
        if self._cursor < len(self._steps):
            target = self._steps[self._cursor]
            self._cursor += 1
        else:  # Plan finished: hold the last target with the gripper open.
            last = self._steps[-1]
            target = ScheduledStep(last.q, False, last.segment, last.kind)
        gripper = 1.0 if target.gripper_closed else -1.0
        if base.control_mode == "ee_delta_pose":
            action = self._task_space_action(target.q, base.control_reference())
        else:
            reference = base.control_reference()
            action = (target.q - reference) / base.action_scales().max_joint_step
        action = np.clip(np.concatenate([action, [gripper]]), -1.0, 1.0).astype(np.float32)
        self.expert.compute_time_s += time.perf_counter() - started
        self.expert.actions += 1
        return action

    def _task_space_action(self, q: np.ndarray, reference: np.ndarray) -> np.ndarray:
        assert self._kinematics is not None
        scales = self.planning.action_scales()
        target = self._kinematics.fk(q)
        translation = (target[:3, 3] - reference[:3, 3]) / scales.max_translation
        rotation = mink.SO3.from_matrix(target[:3, :3] @ reference[:3, :3].T).log()
        return np.concatenate([translation, rotation / scales.max_rotation])

    # --- monitoring and replanning -------------------------------------------------------
    def _monitor(self) -> None:
        base = self.planning
        done = self._cursor
        if done == 0:
            return
        last = self._steps[done - 1]
        finished_stall = last.kind == SegmentKind.GRASP and (
            done == len(self._steps) or self._steps[done].kind != SegmentKind.GRASP
        )
        if finished_stall:
            wanted = self.plan.segments[last.segment].held_object if self.plan else None
            if base.oracle().held_object != wanted:
                self._request_replan(f"grasp of {wanted} did not hold")
                return
        slipped = self._grasp_slip(done)
        if slipped is not None:
            self._request_replan(slipped)
            return
        assert self._kinematics is not None
        planned = self._kinematics.fk(last.q)[:3, 3]
        measured = base.oracle().robot.eef_pose.position
        if np.linalg.norm(planned - measured) > self.tracking_tolerance:
            self._request_replan(
                f"TCP {np.linalg.norm(planned - measured) * 100:.1f} cm off the plan"
            )
            return
        if done >= len(self._steps) and not base.is_success():
            self._request_replan("plan finished without success")

    def _grasp_slip(self, done: int) -> str | None:
        """After the lift that follows a grasp: how far the object moved in the hand, if
        beyond the tolerances."""
        last = self._steps[done - 1]
        lifted = last.kind == SegmentKind.RETREAT and (
            done == len(self._steps) or self._steps[done].segment != last.segment
        )
        if not lifted or self.plan is None or last.segment == 0:
            return None
        grasp = self.plan.segments[last.segment - 1]
        if grasp.kind != SegmentKind.GRASP or grasp.grasp_pose is None:
            return None
        world = self.planning.oracle()
        if world.held_object != grasp.held_object:
            return None
        measured = np.linalg.solve(
            world.object(grasp.held_object).pose.matrix(), world.robot.eef_pose.matrix()
        )
        shift = float(np.linalg.norm(measured[:3, 3] - grasp.grasp_pose[:3, 3]))
        cosine = (np.trace(grasp.grasp_pose[:3, :3].T @ measured[:3, :3]) - 1.0) / 2.0
        turn = float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))
        if shift <= self.grasp_slip_tolerance and turn <= self.grasp_turn_tolerance_deg:
            return None
        return f"{grasp.held_object} shifted in the hand by {shift * 1000:.0f} mm, {turn:.0f} deg"

    def _request_replan(self, reason: str) -> None:
        self.expert.replan_reasons.append(reason)
        if self.expert.replans >= self.max_replans:
            self.expert.status = "failed"
            self.expert.failure = f"replans exhausted; last reason: {reason}"
            self.expert.failure_reason = "replans_exhausted"
            return
        self.expert.replans += 1
        self._replan(initial=False)

    def _replan(self, initial: bool) -> None:
        self.expert.status = "planning"
        world = self.planning.oracle()
        seed = self._plan_seed + 7919 * self.expert.replans
        assert self.solver is not None
        result = self.solver.solve(world, self.budget_s, seed, ik_seed=self._initial_q)
        self.expert.plan_time_s += result.stats.plan_time_s
        if initial:
            self.expert.initial_plan_time_s = result.stats.plan_time_s
        if isinstance(result, PlanFailure):
            self.expert.status = "failed"
            self.expert.failure = f"{result.reason.value}: {result.message}"
            self.expert.failure_reason = result.reason.value
            self.plan, self._steps = None, []
            return
        self.plan = result
        self._steps = schedule(result, self.stall_steps)
        if not self._steps:
            # The goal already holds for the planner (say, a block set down a little
            # off, still rocking) but not yet for the env: hold still with the gripper
            # open for a stall, then the monitor checks success again.
            self._steps = [
                ScheduledStep(world.robot.q.copy(), False, 0, SegmentKind.RELEASE)
            ] * self.stall_steps
        self._cursor = 0
        self.expert.status = "executing"
        self.expert.cost = result.cost
        self.expert.skeleton = result.skeleton
