"""Run one TAMP episode (cheaply, without cameras) and replay it (with cameras).

Planning is the expensive part of data generation, and only successful, filtered
episodes are worth rendering. So the expert runs in a state-only env and records its
actions and the initial simulator state; kept episodes are then replayed from that state
in a camera env. The env is deterministic, so the replay is the same trajectory, which
:func:`replay_episode` verifies bitwise at the end.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from optimus_envs.env import PhysicsDivergedError
from optimus_tamp.datagen.filters import WorkspaceBox, tcp_path_length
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
    actions: np.ndarray  # (T, action_dim) float32
    tcp_positions: np.ndarray  # (T + 1, 3)
    plan_time_s: float
    plan_cost: float
    replans: int
    skeleton: tuple[str, ...]
    wall_time_s: float
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def length(self) -> int:
        return len(self.actions)

    @property
    def path_length(self) -> float:
        return tcp_path_length(self.tcp_positions)

    def in_workspace(self, box: WorkspaceBox) -> bool:
        return box.contains(self.tcp_positions)


def run_expert_episode(expert: TampExpert, seed: int) -> EpisodeRecord:
    """Reset with ``seed`` and let the expert act until the episode ends."""
    started = time.perf_counter()
    base = expert.unwrapped
    expert.reset(seed=seed)
    initial = base.get_sim_state()
    actions, tcp = [], [base.agent_pos()[:3].astype(np.float64)]
    info: dict[str, Any] = {"is_success": False, "expert": expert.expert_info()}
    failure = reason = None
    try:
        while True:
            action = expert.expert_action()
            _, _, terminated, truncated, info = expert.step(action)
            actions.append(action)
            tcp.append(base.data.xpos[base.index.tcp_body].copy())
            if terminated or truncated:
                if truncated and not info["is_success"]:
                    failure, reason = "the episode ran out of steps", "truncated"
                break
    except ExpertFailure as error:  # planning failed or replans ran out
        failure, reason = str(error), expert.expert.failure_reason
        info = {"is_success": False, "expert": expert.expert_info()}
    except PhysicsDivergedError as error:
        failure, reason = str(error), "physics_diverged"
        info = {"is_success": False, "expert": expert.expert_info()}
    stats = info["expert"]
    return EpisodeRecord(
        seed=seed,
        success=bool(info["is_success"]),
        failure=failure or stats.get("failure"),
        failure_reason=reason,
        initial_sim_state=initial,
        final_sim_state=base.get_sim_state(),
        actions=np.array(actions, dtype=np.float32).reshape(
            len(actions), *expert.action_space.shape
        ),
        tcp_positions=np.array(tcp),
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
    action: np.ndarray
    sim_state: np.ndarray


class ReplayMismatch(RuntimeError):
    """A replay did not reproduce the recorded episode (the env is not deterministic)."""


def replay_episode(env: gym.Env, record: EpisodeRecord) -> Iterator[Frame]:
    """Yield (observation before the action, action, simulator state) per step."""
    base = env.unwrapped
    observation, _ = env.reset(options={"sim_state": record.initial_sim_state})
    for action in record.actions:
        state = base.get_sim_state()
        yield Frame(observation, action, state)
        observation, *_ = env.step(action)
    if not np.array_equal(base.get_sim_state(), record.final_sim_state):
        raise ReplayMismatch(
            f"Replaying seed {record.seed} did not reproduce its final simulator state."
        )
