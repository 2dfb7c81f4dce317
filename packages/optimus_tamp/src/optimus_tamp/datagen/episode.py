"""Run one TAMP episode (cheaply, without cameras) and replay it (with cameras).

Planning is the expensive part of data generation, and only successful, filtered
episodes are worth rendering. So the expert runs in a state-only env and records its
actions and the initial simulator state; kept episodes are then replayed from that state
in a camera env. The env is deterministic, so the replay is the same trajectory, which
:func:`replay_episode` verifies bitwise at the end.

With action noise (:mod:`optimus_tamp.datagen.noise`) a record holds two action streams:
``actions``, the expert's clean commands (the training labels), and ``executed_actions``,
what the env was stepped with. The replay steps with the executed ones.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from optimus_envs import EpisodeObserver, GripperChanges, PhysicsDivergedError, run_episode
from optimus_tamp.datagen.filters import WorkspaceBox, tcp_path_length
from optimus_tamp.datagen.noise import ActionNoise
from optimus_tamp.errors import ReplayMismatch
from optimus_tamp.execution.expert import ExpertFailure, TampExpert


@dataclass
class EpisodeRecord:
    """The outcome of one expert episode: enough to replay and to filter it."""

    seed: int
    success: bool
    failure: str | None
    failure_reason: str | None  # short category: a planner FailureReason, truncated, ...
    initial_sim_state: np.ndarray
    final_sim_state: np.ndarray
    actions: np.ndarray  # (T, action_dim) float32: the expert's commands (labels)
    tcp_positions: np.ndarray  # (T + 1, 3)
    plan_time_s: float
    plan_cost: float
    replans: int
    skeleton: tuple[str, ...]
    wall_time_s: float
    extras: dict[str, Any] = field(default_factory=dict)
    # (T, action_dim) float32: what the env was stepped with; None = the same as actions.
    executed_actions: np.ndarray | None = None

    @property
    def stepped_actions(self) -> np.ndarray:
        return self.actions if self.executed_actions is None else self.executed_actions

    @property
    def length(self) -> int:
        return len(self.actions)

    @property
    def path_length(self) -> float:
        return tcp_path_length(self.tcp_positions)

    @property
    def gripper_changes(self) -> int:
        """Changes of the commanded gripper: ``2n`` for a plan with ``n`` grasps; more
        means the expert let go and grasped again (a replan after a slip)."""
        return GripperChanges.of(self.actions)

    def in_workspace(self, box: WorkspaceBox) -> bool:
        return box.contains(self.tcp_positions)


class _TcpPath(EpisodeObserver):
    """The initial simulator state and the TCP's path, for filters and the replay."""

    def __init__(self, env: gym.Env) -> None:
        self.base = env.unwrapped
        self.initial_sim_state = np.empty(0)
        self.points: list[np.ndarray] = []

    def on_reset(self, env: gym.Env, observation: dict[str, Any]) -> None:
        self.initial_sim_state = self.base.get_sim_state()
        self.points = [self.base.tcp_position()]

    def on_step(self, observation: dict[str, Any], info: dict[str, Any]) -> None:
        self.points.append(self.base.tcp_position())


def run_expert_episode(
    expert: TampExpert, seed: int, noise: ActionNoise | None = None
) -> EpisodeRecord:
    """Reset with ``seed`` and let the expert act until the episode ends, stepping with
    its actions perturbed by ``noise`` (none by default)."""
    started = time.perf_counter()
    noise = noise or ActionNoise()
    rng = noise.generator(seed)
    path = _TcpPath(expert)
    run = run_episode(
        expert,
        lambda observation: expert.expert_action(),
        seed=seed,
        perturb=lambda action: noise.perturb(action, rng),
        observers=[path],
        stop_on=(ExpertFailure, PhysicsDivergedError),
    )
    failure = reason = None
    if isinstance(run.error, ExpertFailure):  # planning failed or replans ran out
        failure, reason = str(run.error), expert.expert.failure_reason
    elif isinstance(run.error, PhysicsDivergedError):
        failure, reason = str(run.error), "physics_diverged"
    elif run.truncated and not run.success:
        failure, reason = "the episode ran out of steps", "truncated"
    stats = expert.expert_info()
    shape = (run.steps, *expert.action_space.shape)
    return EpisodeRecord(
        seed=seed,
        success=run.success,
        failure=failure or stats.get("failure"),
        failure_reason=reason,
        initial_sim_state=path.initial_sim_state,
        final_sim_state=expert.unwrapped.get_sim_state(),
        actions=np.array(run.actions, dtype=np.float32).reshape(shape),
        executed_actions=(
            np.array(run.executed_actions, dtype=np.float32).reshape(shape)
            if noise.enabled
            else None
        ),
        tcp_positions=np.array(path.points),
        plan_time_s=float(stats["plan_time_s"]),
        plan_cost=float(stats["cost"]),
        replans=int(stats["replans"]),
        skeleton=tuple(stats["skeleton"]),
        wall_time_s=time.perf_counter() - started,
        extras={
            "compute_time_s": stats["compute_time_s"],
            "initial_plan_time_s": stats["initial_plan_time_s"],
        },
    )


@dataclass(frozen=True)
class Frame:
    observation: dict[str, Any]
    action: np.ndarray  # the label
    executed_action: np.ndarray  # what the env was stepped with
    sim_state: np.ndarray
    next_observation: dict[str, Any]  # after the executed action (robomimic's next_obs)


def replay_episode(env: gym.Env, record: EpisodeRecord) -> Iterator[Frame]:
    """Yield (observation before the action, label, executed action, simulator state,
    observation after it) per step."""
    base = env.unwrapped
    observation, _ = env.reset(options={"sim_state": record.initial_sim_state})
    for action, stepped in zip(record.actions, record.stepped_actions, strict=True):
        state = base.get_sim_state()
        next_observation, *_ = env.step(stepped)
        yield Frame(observation, action, stepped, state, next_observation)
        observation = next_observation
    if not np.array_equal(base.get_sim_state(), record.final_sim_state):
        raise ReplayMismatch(
            f"Replaying seed {record.seed} did not reproduce its final simulator state."
        )
