"""The shared episode loop (optimus_envs.episode) on a real env."""

from __future__ import annotations

import numpy as np
import pytest

import optimus_envs
from optimus_envs.episode import EpisodeObserver, GripperChanges, run_episode


@pytest.fixture(scope="module")
def env():
    env = optimus_envs.make("Optimus/Stack-v0", obs_type="state")
    yield env
    env.close()


def _command(gripper: float, dim: int = 7) -> np.ndarray:
    return np.array([0.0] * (dim - 1) + [gripper], dtype=np.float32)


def test_gripper_changes_count_from_an_open_gripper():
    counter = GripperChanges()
    opens = [counter.observe(_command(g)) for g in (-1, 1, 1, -1, 1)]
    assert opens == [False, False, False, True, False]
    assert counter.count == 3
    # A first close counts: the gripper starts open.
    assert GripperChanges.of(np.stack([_command(g) for g in (1, -1)])) == 2
    assert GripperChanges.of(np.stack([_command(-1)] * 4)) == 0


class _Recorder(EpisodeObserver):
    def __init__(self) -> None:
        self.events: list[str] = []

    def on_reset(self, env, observation) -> None:
        self.events.append("reset")
        assert "environment_state" in observation

    def on_action(self, action) -> None:
        self.events.append("action")

    def on_step(self, observation, info) -> None:
        self.events.append("step")
        assert "is_success" in info


def test_a_capped_episode_is_truncated_and_observed_in_order(env):
    recorder = _Recorder()
    commands = iter([_command(-1), _command(1), _command(1), _command(-1)])
    run = run_episode(env, lambda obs: next(commands), seed=3, max_steps=4, observers=[recorder])
    assert run.steps == 4 and run.truncated and not run.terminated and not run.success
    assert recorder.events == ["reset"] + ["action", "step"] * 4
    assert run.gripper_changes == 2
    assert len(run.act_seconds) == 4 and all(t >= 0 for t in run.act_seconds)


def test_the_same_seed_and_actions_give_the_same_episode(env):
    def final_state(seed: int) -> np.ndarray:
        rng = np.random.default_rng(0)
        run_episode(env, lambda obs: rng.uniform(-1, 1, 7), seed=seed, max_steps=5)
        return env.unwrapped.get_sim_state()

    assert np.array_equal(final_state(11), final_state(11))
    assert not np.array_equal(final_state(11), final_state(12))


def test_perturbed_actions_are_stepped_but_the_commands_are_kept(env):
    run = run_episode(env, lambda obs: _command(-1), seed=0, max_steps=3, perturb=lambda a: a + 0.5)
    assert all(np.array_equal(a, _command(-1)) for a in run.actions)
    assert all(np.allclose(e, _command(-1) + 0.5) for e in run.executed_actions)


class _GaveUp(RuntimeError):
    pass


def test_an_expected_error_ends_the_episode_as_a_failure_and_others_propagate(env):
    def act(obs):
        if act.calls == 2:
            raise _GaveUp("no plan")
        act.calls += 1
        return _command(-1)

    act.calls = 0
    run = run_episode(env, act, seed=0, stop_on=(_GaveUp,))
    assert isinstance(run.error, _GaveUp) and run.steps == 2 and not run.success
    act.calls = 0
    with pytest.raises(_GaveUp):
        run_episode(env, act, seed=0)


def test_rendering_keeps_a_frame_after_the_reset_and_each_step():
    env = optimus_envs.make(
        "Optimus/Stack-v0", obs_type="state", render_mode="rgb_array", render_size=(48, 64)
    )
    try:
        run = run_episode(env, lambda obs: _command(-1), seed=0, max_steps=2, render=True)
    finally:
        env.close()
    assert len(run.frames) == 3 and run.frames[0].shape == (48, 64, 3)
