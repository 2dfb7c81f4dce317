"""Failure reasons, each on a state built for it with the scripted pick and real physics."""

import mujoco
import numpy as np
import pytest

from optimus_envs.outcome import OutcomeTracker
from optimus_envs.scripted import pick_and_place_waypoints, scripted_stack_actions, waypoint_actions

from ..conftest import hold_action


@pytest.fixture
def env(reset_stack_env):
    return reset_stack_env


def _run(env, tracker, actions):
    tracker.observe()
    for action in actions:
        env.step(action)
        tracker.observe()


def _pick_and_place(env, tracker, first, last):
    """Waypoints ``first:last`` of the scripted pick of cube_1 onto cube_0."""
    e = env.unwrapped
    waypoints = pick_and_place_waypoints(e.oracle(), "cube_1", "cube_0")[first:last]
    _run(env, tracker, waypoint_actions(e, waypoints))


def _open_and_wait(env, tracker, steps=20):
    _run(env, tracker, [hold_action(env)] * steps)


def test_success_has_no_failure(env):
    tracker = OutcomeTracker(env.unwrapped)
    _run(env, tracker, scripted_stack_actions(env.unwrapped))
    _open_and_wait(env, tracker, 5)
    outcome = tracker.outcome()
    assert outcome.success and outcome.failure is None and outcome.unmet_facts == ()
    assert env.unwrapped.is_success()


def test_untouched_blocks_were_never_grasped(env):
    tracker = OutcomeTracker(env.unwrapped)
    _open_and_wait(env, tracker)
    outcome = tracker.outcome()
    assert not outcome.success
    assert outcome.failure == "never grasped cube_1"
    assert outcome.unmet_facts == (("On", "cube_1", "cube_0"),)


def test_block_in_hand_is_still_held(env):
    tracker = OutcomeTracker(env.unwrapped)
    _pick_and_place(env, tracker, 0, 4)  # grasp and lift
    assert tracker.outcome().failure == "still holding cube_1"


def test_block_let_go_away_from_the_base_was_dropped_before_it(env):
    tracker = OutcomeTracker(env.unwrapped)
    _pick_and_place(env, tracker, 0, 4)  # lifted where it stood, beside the base
    _open_and_wait(env, tracker)
    assert tracker.outcome().failure == "dropped cube_1 before cube_0"


def test_holding_away_from_the_support_is_told_from_holding_over_it(env):
    tracker = OutcomeTracker(env.unwrapped)
    tracker.observe()
    assert not tracker.holds_away_from_support()  # nothing pinched
    _pick_and_place(env, tracker, 0, 4)  # lifted where it stood, beside the base
    assert tracker.holds_away_from_support()
    _pick_and_place(env, tracker, 4, 5)  # carried to above the base
    assert not tracker.holds_away_from_support()


def test_block_let_go_over_the_base_and_found_beside_it_fell_off(env):
    tracker = OutcomeTracker(env.unwrapped)
    _pick_and_place(env, tracker, 0, 5)  # carried to above the base
    _open_and_wait(env, tracker, steps=5)  # let go over it
    beside = env.unwrapped.oracle().object("cube_0").pose.position + np.array([0.0, 0.1, -0.005])
    _teleport(env, "cube_1", beside)  # where a block that rolled off would lie
    assert tracker.outcome().failure == "cube_1 fell off cube_0"


def test_block_pinched_on_the_base_is_not_released(env):
    tracker = OutcomeTracker(env.unwrapped)
    _pick_and_place(env, tracker, 0, 7)  # placed and let go, fingers still around it
    e = env.unwrapped
    assert e.is_success() or not e.oracle().held_object
    close = hold_action(env)
    close[-1] = 1.0
    _run(env, tracker, [close] * 15)
    outcome = tracker.outcome()
    assert outcome.failure == "not released"
    assert outcome.unmet_facts == ()


def _teleport(env, name, position, velocity=(0.0, 0.0, 0.0)):
    e = env.unwrapped
    slot = e.index.object_slot(name)
    address, dof = e.index.object_qpos[slot], e.index.object_dof[slot]
    e.data.qpos[address : address + 3] = position
    e.data.qpos[address + 3 : address + 7] = (1.0, 0.0, 0.0, 0.0)
    e.data.qvel[dof : dof + 6] = 0.0
    e.data.qvel[dof : dof + 3] = velocity
    mujoco.mj_forward(e.model, e.data)


def test_block_below_the_table_fell_off(env):
    tracker = OutcomeTracker(env.unwrapped)
    _pick_and_place(env, tracker, 0, 4)
    _open_and_wait(env, tracker)
    _teleport(env, "cube_1", (0.5, 1.5, 0.02))  # on the floor, beyond the table
    assert tracker.outcome().failure == "cube_1 fell off the table"


def test_block_moving_on_the_base_is_not_settled(env):
    tracker = OutcomeTracker(env.unwrapped)
    _pick_and_place(env, tracker, 0, 4)
    _open_and_wait(env, tracker)
    base = env.unwrapped.oracle().object("cube_0").pose.position
    # Half a millimetre into the base, so the contact is there without a settling step.
    on_top = np.array([base[0], base[1], base[2] + 0.025 + 0.02 - 5e-4])
    _teleport(env, "cube_1", on_top, velocity=(0.3, 0.0, 0.0))
    outcome = tracker.outcome()
    assert outcome.failure == "cube_1 not settled on cube_0"
    _teleport(env, "cube_1", on_top)  # the same pose at rest is the goal
    assert tracker.outcome().success
