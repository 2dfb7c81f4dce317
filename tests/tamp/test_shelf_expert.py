"""The TAMP expert in the Shelf family: side grasps, horizontal approaches, no grazing."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from optimus_tamp.execution.expert import TampExpert
from optimus_tamp.planner.results import SegmentKind, TampPlan

from .conftest import static_contacts

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def expert():
    env = TampExpert(gym.make("Optimus/ShelfPick-1-v0", obs_type="state"))
    yield env
    env.close()


def _run(expert, seed):
    """Run one episode; return (success, held_success_seen, touched static geoms, plan)."""
    expert.reset(seed=seed)
    plan = expert.plan
    touched: set[str] = set()
    success_while_held = False
    while True:
        _, _, terminated, truncated, info = expert.step(expert.expert_action())
        touched |= static_contacts(expert.unwrapped)
        world = expert.unwrapped.oracle()
        if world.held_object is not None and expert.unwrapped.is_success():
            success_while_held = True
        if terminated or truncated:
            return bool(info["is_success"]), success_while_held, touched, plan


@pytest.mark.parametrize("seed", SEEDS)
def test_the_expert_moves_the_object_up_a_rung_without_grazing_the_shelf(expert, seed):
    success, success_while_held, touched, plan = _run(expert, seed)
    assert success, expert.expert_info()
    assert not success_while_held  # an object still in the hand never counts
    assert not touched, f"the robot touched {touched}"
    assert isinstance(plan, TampPlan)
    assert any(s.startswith("(place object") and "rung_middle" in s for s in plan.skeleton)


def test_shelf_grasps_enter_horizontally_and_leave_before_rising(expert):
    expert.reset(seed=SEEDS[0])
    plan = expert.plan
    assert isinstance(plan, TampPlan)
    kinematics = expert._kinematics
    for segment in plan.segments:
        if segment.kind not in (SegmentKind.APPROACH, SegmentKind.RETREAT):
            continue
        tcp = np.array([kinematics.fk(q)[:3, 3] for q in segment.trajectory.positions])
        if segment.kind == SegmentKind.RETREAT:
            tcp = tcp[::-1]  # a retreat is its approach reversed
        rise = tcp[:, 2].max() - tcp[:, 2].min()
        travel = np.linalg.norm(tcp[-1, :2] - tcp[0, :2])
        # In from outside the rung's footprint, then down a few centimetres onto the grasp.
        assert travel > 0.05, segment
        assert rise < 0.06, segment
        approach = kinematics.fk(segment.trajectory.positions[-1])[:3, 2]
        assert abs(approach[2]) < np.sin(np.deg2rad(30)), approach


def test_the_expert_and_datagen_take_the_registered_budget(tmp_path):
    from optimus_tamp.datagen.config import DatagenConfig

    shelf = TampExpert(gym.make("Optimus/ShelfPick-1-v0", obs_type="state"))
    stack = TampExpert(gym.make("Optimus/Stack-v0", obs_type="state"))
    assert shelf.solver_config.budget_s == 15.0
    assert stack.solver_config is None  # the solver's own default and per-object scaling
    out = tmp_path / "d"
    assert DatagenConfig("Optimus/ShelfPick-1-v0", 1, out).plan_budget_s == 15.0
    assert DatagenConfig("Optimus/Stack-v0", 1, out).plan_budget_s == 5.0
    assert DatagenConfig("Optimus/ShelfPick-1-v0", 1, out, plan_budget_s=3.0).plan_budget_s == 3.0
    shelf.close()
    stack.close()
