"""Bind a plan skeleton: turn its optimistic objects into grasps, poses and trajectories.

The skeleton's manipulation steps are bound in plan order by depth-first search with
chronological backtracking. Each step enumerates candidates from its streams (grasps in
preference order, sampled placements, IK with straight-line approach and retreat), each
checked against the scene *as the plan has left it*; a candidate also needs a motion from
the previous configuration (RRTConnect). When a step runs out of candidates the search
backtracks to the previous step's next candidate, a bounded number of times.

A failed binding reports two kinds of knowledge for the next search:

- the stream instances that produced nothing usable (penalised, then disabled), and
- *blockers*: objects whose current pose made every candidate of a pick or place collide.
  They become ``BlocksPick``/``BlocksPlace`` facts, the negative outcome of PDDLStream's
  collision test streams, so the next skeleton clears them out of the way first.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from optimus_envs.planning import MeshGeometry
from optimus_tamp.errors import InvalidInputError
from optimus_tamp.geometry.collision import GRASP_CONTACT_BODIES, CollisionChecker
from optimus_tamp.geometry.grasps import (
    Grasp,
    exit_distance,
    object_grasps,
    rank_grasps,
    rank_side_grasps,
    side_grasps,
)
from optimus_tamp.geometry.motion import plan_motion
from optimus_tamp.geometry.placements import (
    DEFAULT_CLEARANCE,
    placement_poses,
    stable_rotations,
)
from optimus_tamp.geometry.timing import shortcut
from optimus_tamp.geometry.transforms import matrix_to_quat
from optimus_tamp.planner.config import SolverConfig
from optimus_tamp.planner.optimistic import Blocker, OptimisticProblem, StreamKey
from optimus_tamp.planner.scene import PlanningScene, SceneState
from optimus_tamp.symbolic.grounding import GroundAction


@dataclass(frozen=True)
class ManipulationStep:
    """A pick or place and the move that precedes it."""

    action: GroundAction
    move: GroundAction | None

    @property
    def kind(self) -> str:
        return self.action.name

    @property
    def obj(self) -> str:
        return self.action.arguments[0]

    def argument(self, role: str) -> str:
        roles = {"pick": ("o", "p", "g", "q"), "place": ("o", "p", "r", "pr", "g", "q")}
        return self.action.arguments[roles[self.kind].index(role)]


@dataclass(frozen=True)
class BoundStep:
    step: ManipulationStep
    motion_path: list[np.ndarray]  # previous configuration -> approach configuration
    approach_path: list[np.ndarray]  # approach configuration -> grasp/release configuration
    grasp: Grasp
    object_pose: np.ndarray  # where the object is picked from or placed at


@dataclass
class BindingResult:
    steps: list[BoundStep] | None
    failed: list[StreamKey] = field(default_factory=list)
    blockers: list[Blocker] = field(default_factory=list)
    reason: str = ""
    candidates_tried: int = 0
    backtracks: int = 0
    frontier: int = -1  # the deepest step any candidate reached

    @property
    def cost(self) -> float:
        """Joint path length (infinity norm; approach counted down and up) plus one per step."""
        assert self.steps is not None
        length = 0.0
        for bound in self.steps:
            for path in (bound.motion_path, bound.approach_path, bound.approach_path):
                length += sum(np.abs(b - a).max() for a, b in pairwise(path))
        return length + len(self.steps)


@dataclass
class _Candidate:
    grasp: Grasp
    object_pose: np.ndarray
    approach_path: list[np.ndarray]


def split_skeleton(plan: tuple[GroundAction, ...]) -> list[ManipulationStep]:
    steps, move = [], None
    for action in plan:
        if action.name.startswith("move"):
            move = action
        elif action.name in ("pick", "place"):
            steps.append(ManipulationStep(action, move))
            move = None
        else:
            raise InvalidInputError(f"The binder does not know action {action.name!r}.")
    return steps


class _Budget:
    """One binding's deadline and backtrack allowance.

    Candidate generators and motion planning check the deadline themselves: an
    unreachable placement makes a generator run IK after IK without yielding. Checked
    only between candidates, a solve with an out-of-reach goal overran its budget by the
    candidate in progress; checked inside, it returns about on time.
    """

    def __init__(self, deadline: float, max_backtracks: int) -> None:
        self.deadline = deadline
        self.backtracks_left = max_backtracks

    @property
    def out_of_time(self) -> bool:
        return time.perf_counter() > self.deadline

    @property
    def exhausted(self) -> bool:
        return self.out_of_time or self.backtracks_left < 0


class SkeletonBinder:
    """Binds skeletons of one optimistic problem in one planning scene."""

    def __init__(
        self,
        scene: PlanningScene,
        problem: OptimisticProblem,
        initial: SceneState,
        initial_values: dict[str, object],
        ik_seed: np.ndarray,
        config: SolverConfig,
        rng: np.random.Generator,
    ) -> None:
        self.scene = scene
        self.problem = problem
        self.initial = initial
        self.initial_values = initial_values
        self.ik_seed = ik_seed
        self.config = config
        self.rng = rng
        self._grasp_sets = {
            name: object_grasps(geometry) for name, geometry in scene.geometries.items()
        }
        self._side_grasp_sets = {
            name: side_grasps(geometry) for name, geometry in scene.geometries.items()
        }
        self._stable_rotations: dict[str, list[np.ndarray]] = {}

    def _other_stable_rotations(self, obj: str) -> list[np.ndarray] | None:
        geometry = self.scene.geometries[obj]
        if not isinstance(geometry, MeshGeometry):
            return None
        if obj not in self._stable_rotations:
            self._stable_rotations[obj] = stable_rotations(geometry)
        return self._stable_rotations[obj]

    def bind(self, plan: tuple[GroundAction, ...], deadline: float) -> BindingResult:
        steps = split_skeleton(plan)
        result = BindingResult(None)
        budget = _Budget(deadline, self.config.binding.max_backtracks)
        result.steps = self._bind_from(
            0, steps, self.initial.copy(), dict(self.initial_values), budget, result
        )
        if result.steps is None and not result.reason:
            result.reason = "no candidate survived"
        result.backtracks = self.config.binding.max_backtracks - budget.backtracks_left
        return result

    # --- depth-first binding -------------------------------------------------------------
    def _bind_from(
        self,
        index: int,
        steps: list[ManipulationStep],
        state: SceneState,
        values: dict[str, object],
        budget: _Budget,
        result: BindingResult,
    ) -> list[BoundStep] | None:
        if index == len(steps):
            return []
        step = steps[index]
        result.frontier = max(result.frontier, index)
        blockers: list[frozenset[str]] = []
        tried = 0
        side = self._reached_from_the_side(index, steps, state)
        for candidate in self._candidates(step, state, values, blockers, budget, side):
            if budget.exhausted:
                result.reason = result.reason or "binding budget ran out"
                return None
            tried += 1
            result.candidates_tried += 1
            motion = self._motion(state, candidate.approach_path[0], budget.deadline, side)
            if motion is None:
                if budget.out_of_time:  # the deadline, not the stream, cut the search
                    result.reason = result.reason or "binding budget ran out"
                    return None
                result.failed.append(self.problem.key_of(step.argument("q")))
                continue
            new_values = dict(values)
            new_values[step.argument("g")] = candidate.grasp
            new_values[step.argument("p")] = candidate.object_pose
            new_values[step.argument("q")] = candidate.approach_path[0]
            following = self._after(step, state, candidate)
            rest = self._bind_from(index + 1, steps, following, new_values, budget, result)
            if rest is not None:
                return [
                    BoundStep(
                        step,
                        motion,
                        candidate.approach_path,
                        candidate.grasp,
                        candidate.object_pose,
                    ),
                    *rest,
                ]
            budget.backtracks_left -= 1
            if budget.exhausted:
                return None
        if budget.out_of_time:  # the generator stopped early: no stream is at fault
            result.reason = result.reason or "binding budget ran out"
            return None
        # Only the deepest failing step is at fault; the steps above it were just
        # backtracked over and must not be penalised for it.
        if index == result.frontier:
            self._record_failure(step, state, tried, blockers, result)
        return None

    def _record_failure(
        self,
        step: ManipulationStep,
        state: SceneState,
        tried: int,
        blocker_sets: list[frozenset[str]],
        result: BindingResult,
    ) -> None:
        # Learn the smallest set of objects whose removal frees some candidate: the
        # learnt facts mean "blocked while any of these is there". A blocked step is the
        # scene's fault, not its streams', so those are not penalised for it.
        # Candidates come in preference order (top-down grasps first): ties go to them.
        blockers = min(blocker_sets, key=len, default=frozenset())
        if tried == 0 and blockers:
            pose_key = self.problem.key_of(step.argument("p"))
            for blocker in sorted(blockers):
                blocker_key = self.problem.key_of(state.pose_names[blocker])
                result.blockers.append(Blocker(step.kind, blocker, blocker_key, step.obj, pose_key))
        else:
            result.failed.extend(
                self.problem.key_of(step.argument(role))
                for role in ("p", "q")
                if step.argument(role) in self.problem.placeholders
            )
        if not result.reason:
            detail = (
                f", blocked by {', '.join(sorted(blockers))}" if tried == 0 and blockers else ""
            )
            result.reason = f"no feasible {step.kind} of {step.obj} ({step.action}){detail}"

    def _after(
        self, step: ManipulationStep, state: SceneState, candidate: _Candidate
    ) -> SceneState:
        following = state.copy()
        following.conf = candidate.approach_path[0].copy()
        if step.kind == "pick":
            following.held = (step.obj, candidate.grasp)
            following.supports[step.obj] = None
        else:
            following.held = None
            following.object_poses[step.obj] = candidate.object_pose.copy()
            following.supports[step.obj] = step.argument("r")
            following.pose_names[step.obj] = step.argument("p")
        return following

    def _motion(
        self, state: SceneState, goal: np.ndarray, deadline: float, side: bool = False
    ) -> list[np.ndarray] | None:
        world = self.scene.configure(state)
        checker = CollisionChecker(world, state.held[0] if state.held else None)
        seed = int(self.rng.integers(1, 2**31 - 1))
        motion = self.config.motion
        if side:
            motion = dataclasses.replace(motion, simplify=self.config.binding.side_simplify)
        result = plan_motion(
            checker,
            state.conf,
            goal,
            self.scene.lower,
            self.scene.upper,
            seed,
            motion,
            deadline=deadline,
        )
        if result.path is None:
            return None
        return shortcut(result.path, checker, self.rng, self.config.timing.shortcut_iterations)

    # --- candidates ----------------------------------------------------------------------
    def _reached_from_the_side(
        self, index: int, steps: list[ManipulationStep], state: SceneState
    ) -> bool:
        """Whether the step's support has a board above it (a shelf rung), so the hand
        must come in horizontally; a pick also takes a side grasp when the object's next
        place is under a board, since the hand keeps its grasp."""
        step = steps[index]
        covered = self.scene.covered
        if step.kind == "place":
            return step.argument("r") in covered
        if state.supports.get(step.obj) in covered:
            return True
        for later in steps[index + 1 :]:
            if later.kind == "place" and later.obj == step.obj:
                return later.argument("r") in covered
        return False

    def _candidates(
        self,
        step: ManipulationStep,
        state: SceneState,
        values: dict[str, object],
        blockers: list[frozenset[str]],
        budget: _Budget,
        side: bool,
    ) -> Iterator[_Candidate]:
        if step.kind == "pick":
            yield from self._pick_candidates(step, state, values, blockers, budget, side)
        else:
            yield from self._place_candidates(step, state, values, blockers, budget, side)

    def _note_blockers(
        self, hits: set[str] | None, ignore: set[str], blockers: list[frozenset[str]]
    ) -> bool:
        """True when the check was free; otherwise, if only movable objects were hit (so
        moving them would free this candidate), remember which."""
        if hits is None:
            return True
        hits = hits - ignore
        if hits and all(h in self.scene.geometries for h in hits):
            blockers.append(frozenset(hits))
        return False

    def _grasp_options(
        self, step: ManipulationStep, state: SceneState, values: dict, side: bool
    ) -> list[Grasp]:
        name = step.argument("g")
        if name in values:
            return [values[name]]  # type: ignore[list-item]
        reference = self.scene.kinematics.fk(self.ik_seed)
        pose = state.object_poses[step.obj]
        if side:
            ranked = rank_side_grasps(
                self._side_grasp_sets[step.obj],
                pose,
                reference,
                self.scene.kinematics.base[:3, 3],
                self.config.binding.side_max_tilt_deg,
            )
            # All of them: the pick counts only the ones the arm can reach (below).
            return ranked
        ranked = rank_grasps(self._grasp_sets[step.obj], pose, reference)
        return ranked[: self.config.binding.max_grasp_candidates]

    def _approach(
        self, tcp_target: np.ndarray, side_support: str | None = None
    ) -> list[np.ndarray] | None:
        """IK for the approach's first pose and the straight moves onto ``tcp_target``.

        From above by default: the pose ``approach_distance`` above, then straight down.
        Under a board (``side_support``, a shelf rung): from outside the support's
        footprint along the grasp's horizontal approach, ``side_lift`` above the target,
        straight in, then straight down onto it; the retreat reverses it (up, then out),
        so the hand leaves the shelf before moving up or down.
        """
        kinematics = self.scene.kinematics
        binding = self.config.binding
        if side_support is None:
            above = tcp_target.copy()
            above[2, 3] += binding.approach_distance
            start = kinematics.ik(above, self.ik_seed, self.config.ik, self.rng)
            if start is None:
                return None
            return kinematics.straight_line(
                start, tcp_target, binding.straight_line_step, self.config.ik
            )
        direction = tcp_target[:2, 2] / max(float(np.linalg.norm(tcp_target[:2, 2])), 1e-9)
        support = self.scene.surfaces[side_support]
        back = exit_distance(tcp_target[:2, 3], direction, support.pose, support.half_extents)
        lifted = tcp_target.copy()
        lifted[2, 3] += binding.side_lift
        outside = lifted.copy()
        outside[:2, 3] -= direction * (back + binding.side_exit_margin)
        ik = dataclasses.replace(self.config.ik, max_restarts=binding.side_ik_restarts)
        start = kinematics.ik(outside, self.ik_seed, ik, self.rng)
        if start is None:
            return None
        inward = kinematics.straight_line(start, lifted, binding.straight_line_step, self.config.ik)
        if inward is None:
            return None
        down = kinematics.straight_line(
            inward[-1], tcp_target, binding.straight_line_step, self.config.ik
        )
        return None if down is None else [*inward, *down[1:]]

    def _pick_candidates(
        self,
        step: ManipulationStep,
        state: SceneState,
        values: dict,
        blockers: list[frozenset[str]],
        budget: _Budget,
        side: bool,
    ) -> Iterator[_Candidate]:
        obj = step.obj
        pose = state.object_poses[obj]
        support = state.supports.get(obj)
        side_support = support if side and support in self.scene.covered else None
        reachable = 0
        for grasp in self._grasp_options(step, state, values, side):
            if budget.out_of_time or reachable >= self.config.binding.max_side_grasp_candidates:
                return
            path = self._approach(pose @ grasp.tcp_in_object, side_support)
            if path is None:
                continue
            # Side grasps come all ranked: deep in a shelf the best-facing ones are often
            # out of the arm's reach, and only those it can reach count towards the limit.
            reachable += side
            # Descend with the hand empty, then lift the object off its support.
            world = self.scene.configure(state, path[0])
            if not self._note_blockers(
                CollisionChecker(world).first_collision(path), {obj}, blockers
            ):
                continue
            holding = state.copy()
            holding.held = (obj, grasp)
            holding.conf = path[-1]
            world = self.scene.configure(holding)
            allowed = [(obj, support)] if support else []
            hits = CollisionChecker(world, obj, allowed).first_collision(path[::-1])
            if not self._note_blockers(hits, {obj, support or ""}, blockers):
                continue
            yield _Candidate(grasp, pose.copy(), path)

    def _place_candidates(
        self,
        step: ManipulationStep,
        state: SceneState,
        values: dict,
        blockers: list[frozenset[str]],
        budget: _Budget,
        side: bool,
    ) -> Iterator[_Candidate]:
        obj, support = step.obj, step.argument("r")
        assert state.held is not None and state.held[0] == obj
        grasp = state.held[1]
        pose_name = step.argument("p")
        if pose_name in values:
            pose = values[pose_name].copy()  # type: ignore[attr-defined]
            if pose_name in self.initial_values:
                # Initial poses are resting poses: release just above, as for samples.
                pose[2, 3] += DEFAULT_CLEARANCE
            poses = iter([pose])
        else:
            poses = placement_poses(
                state.object_poses[obj][:3, :3],
                self.scene.geometries[obj],
                self.scene.support_geometry(support, state),
                self.rng,
                self.config.binding.max_placement_candidates,
                other_stable_rotations=self._other_stable_rotations(obj),
            )
        ignore = {obj, support}
        for pose in poses:
            if budget.out_of_time:
                return
            if not self._note_blockers(self._placement_hits(state, obj, pose), ignore, blockers):
                continue
            path = self._approach(pose @ grasp.tcp_in_object, support if side else None)
            if path is None:
                continue
            carrying = state.copy()
            carrying.conf = path[0]
            hits = CollisionChecker(self.scene.configure(carrying), obj).first_collision(path)
            if not self._note_blockers(hits, ignore, blockers):
                continue
            released = state.copy()
            released.held = None
            released.object_poses[obj] = pose
            released.conf = path[-1]
            world = self.scene.configure(released)
            allowed = [(obj, body) for body in GRASP_CONTACT_BODIES]
            hits = CollisionChecker(world, allowed=allowed).first_collision(path[::-1])
            if not self._note_blockers(hits, ignore, blockers):
                continue
            yield _Candidate(grasp, pose.copy(), path)

    def _placement_hits(self, state: SceneState, obj: str, pose: np.ndarray) -> set[str] | None:
        """What the object would overlap at ``pose``, or None if the spot is free."""
        released = state.copy()
        released.held = None
        released.object_poses[obj] = pose
        world = self.scene.configure(released)
        world.set_object_pose(obj, pose[:3, 3], matrix_to_quat(pose[:3, :3]))
        entity_a, entity_b, distance = world.contact_entities()
        target = world.entity_ids([obj])[0]
        names = world.entity_names
        hand = set(GRASP_CONTACT_BODIES)
        hits = {
            names[b if a == target else a]
            for a, b, d in zip(entity_a, entity_b, distance, strict=True)
            if d < -1e-4 and target in (a, b) and names[b if a == target else a] not in hand
        }
        return hits or None
