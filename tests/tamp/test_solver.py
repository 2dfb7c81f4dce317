"""The TAMP solver on real scenes: task-plan adaptation, failures, determinism, replanning."""

import dataclasses
import time

import gymnasium as gym
import numpy as np
import pytest

from optimus_envs.world_state import Pose, Surface
from optimus_tamp.execution.expert import TampExpert
from optimus_tamp.planner.results import FailureReason, PlanFailure, TampPlan
from optimus_tamp.planner.solver import TampSolver

from .conftest import run_expert_checking_contacts, static_contacts


def _solve(env, world=None, budget_s=5.0, seed=0):
    return TampSolver(env.collision_world()).solve(world or env.oracle(), budget_s, seed)


def test_stack_adapt_moves_the_base_block_first():
    env = gym.make("Optimus/StackAdapt-v0", obs_type="state").unwrapped
    env.reset(seed=0)
    world = env.oracle()
    assert world.object("cube_0").pose.position[1] > 0  # starts on the other platform
    plan = _solve(env, world)
    assert isinstance(plan, TampPlan), plan
    manipulations = [s for s in plan.skeleton if s.startswith(("(pick", "(place"))]
    assert manipulations[0].startswith("(pick cube_0")
    assert manipulations[1].startswith("(place cube_0") and "platform_target" in manipulations[1]
    assert manipulations[2].startswith("(pick cube_1")
    assert manipulations[3].startswith("(place cube_1") and "cube_0" in manipulations[3]


def test_stack_adapt_with_the_base_in_place_only_stacks():
    env = gym.make("Optimus/StackAdapt-v0", obs_type="state").unwrapped
    env.reset(seed=2)
    assert env.oracle().object("cube_0").pose.position[1] < 0  # already on the target
    plan = _solve(env)
    assert isinstance(plan, TampPlan)
    assert [s.split()[0] for s in plan.skeleton if "pick" in s] == ["(pick"]


def test_symbolically_impossible_goal_fails_fast(stack_env):
    world = dataclasses.replace(
        stack_env.oracle(), goal=(("On", "cube_0", "cube_1"), ("On", "cube_1", "cube_0"))
    )
    result = _solve(stack_env, world, budget_s=5.0)
    assert isinstance(result, PlanFailure)
    assert result.reason == FailureReason.NO_SKELETON
    # Fast by count, not by the clock: the symbolic search alone refuted the goal.
    assert result.stats.bindings_tried == 0


def _far_platform_world(env):
    """Stack's scene with the goal of placing cube_1 on a platform out of the arm's reach."""
    far = Surface("far_platform", Pose([2.5, 0.0, 0.79], [1.0, 0, 0, 0]), [0.1, 0.1, 0.01])
    base = env.oracle()
    return dataclasses.replace(
        base, surfaces=(*base.surfaces, far), goal=(("On", "cube_1", "far_platform"),)
    )


def _timed_solve(solver, world, budget_s):
    started = time.perf_counter()
    result = solver.solve(world, budget_s, 0)
    return result, time.perf_counter() - started


def test_unreachable_placement_fails_with_a_reason_naming_it(stack_env):
    solver = TampSolver(stack_env.collision_world())
    # A budget long enough for the search to end by itself: every placement fails IK.
    result, _ = _timed_solve(solver, _far_platform_world(stack_env), 30.0)
    assert isinstance(result, PlanFailure)
    assert result.reason == FailureReason.BINDING_FAILED
    assert "place cube_1" in result.message
    assert any("far_platform" in key for key in result.binding_failures)


def test_a_budget_shorter_than_the_search_cuts_it_off(stack_env):
    solver = TampSolver(stack_env.collision_world())
    world = _far_platform_world(stack_env)
    _, exhausted_s = _timed_solve(solver, world, 30.0)  # the search's own length, here
    budget = exhausted_s / 4
    result, elapsed = _timed_solve(solver, world, budget)
    assert isinstance(result, PlanFailure) and result.reason == FailureReason.TIMEOUT
    # Candidate generators and motion planning check the deadline themselves, so the
    # solver returns close to it; one that ignored its budget would run until the search
    # ended, at ``exhausted_s``. The margin is wide, so a loaded machine cannot fail it.
    assert elapsed < budget + exhausted_s / 2, (elapsed, budget, exhausted_s)


def test_unknown_goal_objects_are_an_invalid_problem(stack_env):
    world = dataclasses.replace(stack_env.oracle(), goal=(("On", "cube_7", "table"),))
    result = _solve(stack_env, world)
    assert isinstance(result, PlanFailure) and result.reason == FailureReason.INVALID_PROBLEM


def test_same_seed_same_plan(stack_env):
    first, second = _solve(stack_env, seed=4), _solve(stack_env, seed=4)
    assert isinstance(first, TampPlan) and isinstance(second, TampPlan)
    assert first.skeleton == second.skeleton
    assert np.array_equal(first.joint_positions(), second.joint_positions())


def test_plans_start_from_a_held_object():
    env = TampExpert(gym.make("Optimus/Stack-v0", obs_type="state"))
    env.reset(seed=1)
    base = env.unwrapped
    while base.oracle().held_object is None or env._steps[env._cursor - 1].kind != "retreat":
        env.step(env.expert_action())
    world = base.oracle()
    assert world.held_object == "cube_1"
    plan = TampSolver(base.collision_world()).solve(world, 5.0, seed=0)
    assert isinstance(plan, TampPlan), plan
    assert plan.skeleton[0].startswith("(move_holding") and plan.skeleton[1].startswith("(place")


@pytest.mark.parametrize("env_id", ["Optimus/StackThree-v0"])
def test_plans_are_collision_free_and_continuous(env_id):
    env = gym.make(env_id, obs_type="state").unwrapped
    env.reset(seed=3)
    plan = _solve(env)
    assert isinstance(plan, TampPlan)
    positions = plan.joint_positions()
    step = np.abs(np.diff(positions, axis=0)).max(axis=1)
    assert step.max() < 0.15  # no jumps between control steps (20 Hz)
    lower, upper = env.oracle().robot.joint_lower, env.oracle().robot.joint_upper
    assert np.all(positions >= lower - 1e-9) and np.all(positions <= upper + 1e-9)
    # Executed, the plan never touches the fixed scene (MuJoCo's real contacts).
    success, _, touched = run_expert_checking_contacts(
        TampExpert(gym.make(env_id, obs_type="state")), seed=3
    )
    assert success and not touched, touched


def test_the_executed_contact_check_sees_a_hand_driven_into_the_table():
    """The check the collision-free tests rely on does report a real collision."""
    env = gym.make("Optimus/Stack-v0", obs_type="state")
    env.reset(seed=0)
    touched = set()
    for _ in range(30):
        env.step(np.array([0.3, 0.4, -1.0, 0.0, 0.0, 0.0, -1.0], np.float32))
        touched |= static_contacts(env.unwrapped)
    assert "table" in touched
    env.close()
