"""One episode loop for every agent: the expert video, data generation and evaluation.

An agent is a callable ``act(observation) -> action``; a policy wraps its
``select_action``, the TAMP expert ignores the observation and returns its next planned
command. :func:`run_episode` resets the env, steps it until it terminates, truncates, hits
``max_steps`` or ``act`` raises one of ``stop_on``, and returns what every caller needs
(actions, the time each ``act`` took, the commanded gripper's changes, optional frames).
What only one caller needs (failure analysis, the TCP path, progress bars) is an
:class:`EpisodeObserver`, so there is one loop and one gripper-change counter.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

Observation = dict[str, Any]
Act = Callable[[Observation], np.ndarray]


class GripperChanges:
    """Counts changes of the commanded gripper between open and closed.

    The gripper command is every Optimus action's last dimension (> 0 closes), and the
    gripper starts each episode open. The TAMP expert changes it twice per object it
    moves; an agent that changes it far more often lets go and re-grasps mid-task.
    """

    def __init__(self) -> None:
        self.closed = False
        self.count = 0

    def observe(self, action: np.ndarray) -> bool:
        """Count ``action``'s gripper command; return whether it opens a closed gripper."""
        closed = bool(action[-1] > 0)
        opens = self.closed and not closed
        self.count += closed != self.closed
        self.closed = closed
        return opens

    @classmethod
    def of(cls, actions: np.ndarray) -> int:
        """The changes over a whole ``(T, action_dim)`` episode of commands."""
        counter = cls()
        for action in actions:
            counter.observe(action)
        return counter.count


class EpisodeObserver:
    """Hooks into :func:`run_episode`; override the ones you need (each does nothing)."""

    def on_reset(self, env: gym.Env, observation: Observation) -> None:
        """After the reset, before the first action."""

    def on_action(self, action: np.ndarray) -> None:
        """Before the env is stepped with ``action`` (the command ``act`` returned)."""

    def on_step(self, observation: Observation, info: dict[str, Any]) -> None:
        """After each step, with the new observation and the step's info."""


@dataclass
class EpisodeRun:
    """What one episode did.

    ``actions`` are the commands ``act`` returned; ``executed_actions`` what the env was
    stepped with (different only under ``perturb``). ``error`` is the exception of
    ``stop_on`` that ended the episode early, if one did.
    """

    steps: int = 0
    total_reward: float = 0.0
    success: bool = False
    terminated: bool = False
    truncated: bool = False
    info: dict[str, Any] = field(default_factory=dict)
    error: BaseException | None = None
    actions: list[np.ndarray] = field(default_factory=list)
    executed_actions: list[np.ndarray] = field(default_factory=list)
    act_seconds: list[float] = field(default_factory=list)
    gripper_changes: int = 0
    frames: list[np.ndarray] = field(default_factory=list)


def run_episode(
    env: gym.Env,
    act: Act,
    *,
    seed: int | None = None,
    options: dict[str, Any] | None = None,
    perturb: Callable[[np.ndarray], np.ndarray] | None = None,
    max_steps: int | None = None,
    render: bool = False,
    observers: Sequence[EpisodeObserver] = (),
    stop_on: tuple[type[BaseException], ...] = (),
) -> EpisodeRun:
    """Reset ``env`` with ``seed`` and ``options``, then step it with ``act`` until the
    episode ends.

    ``perturb`` turns each command into the executed action (data generation's action
    noise); ``max_steps`` ends the episode as truncated before the env's own limit;
    ``render`` keeps ``env.render()`` after the reset and after every step. An exception
    of a type in ``stop_on`` raised by ``act`` or ``env.step`` ends the episode as a
    failure with the exception in :attr:`EpisodeRun.error`; any other propagates.
    """
    run = EpisodeRun()
    gripper = GripperChanges()
    observation, run.info = env.reset(seed=seed, options=options)
    for observer in observers:
        observer.on_reset(env, observation)
    if render:
        run.frames.append(env.render())
    try:
        while max_steps is None or run.steps < max_steps:
            started = time.perf_counter()
            action = act(observation)
            run.act_seconds.append(time.perf_counter() - started)
            executed = action if perturb is None else perturb(action)
            gripper.observe(action)
            for observer in observers:
                observer.on_action(action)
            observation, reward, run.terminated, run.truncated, run.info = env.step(executed)
            run.total_reward += float(reward)
            run.actions.append(action)
            run.executed_actions.append(executed)
            run.steps += 1
            for observer in observers:
                observer.on_step(observation, run.info)
            if render:
                run.frames.append(env.render())
            if run.terminated or run.truncated:
                break
        else:
            run.truncated = True
    except stop_on as error:
        run.error = error
    run.success = run.error is None and bool(run.info.get("is_success", False))
    run.gripper_changes = gripper.count
    return run
