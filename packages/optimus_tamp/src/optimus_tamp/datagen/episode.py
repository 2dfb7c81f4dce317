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

from optimus_envs.env import PhysicsDivergedError
from optimus_tamp.datagen.filters import WorkspaceBox, tcp_path_length
from optimus_tamp.datagen.noise import ActionNoise
from optimus_tamp.execution.expert import ExpertFailure, TampExpert


def count_gripper_changes(actions: np.ndarray) -> int:
    """How often one episode's gripper command (the last action dim) flips between open
    and close.

    A plan with ``n`` grasps has ``2n``; more means the expert let go and grasped again (a
    replan after a slip), which is what a policy learns opening from.
    """
    closed = actions[:, -1] > 0
    return int(np.count_nonzero(closed[1:] != closed[:-1]))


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
        return count_gripper_changes(self.actions)

    def in_workspace(self, box: WorkspaceBox) -> bool:
        return box.contains(self.tcp_positions)


def run_expert_episode(
    expert: TampExpert, seed: int, noise: ActionNoise | None = None
) -> EpisodeRecord:
    """Reset with ``seed`` and let the expert act until the episode ends, stepping with
    its actions perturbed by ``noise`` (none by default)."""
    started = time.perf_counter()
    base = expert.unwrapped
    noise = noise or ActionNoise()
    rng = noise.generator(seed)
    expert.reset(seed=seed)
    initial = base.get_sim_state()
    actions, executed, tcp = [], [], [base.agent_pos()[:3].astype(np.float64)]
    info: dict[str, Any] = {"is_success": False, "expert": expert.expert_info()}
    failure = reason = None
    try:
        while True:
            action = expert.expert_action()
            stepped = noise.perturb(action, rng)
            _, _, terminated, truncated, info = expert.step(stepped)
            actions.append(action)
            executed.append(stepped)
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
    shape = (len(actions), *expert.action_space.shape)
    return EpisodeRecord(
        seed=seed,
        success=bool(info["is_success"]),
        failure=failure or stats.get("failure"),
        failure_reason=reason,
        initial_sim_state=initial,
        final_sim_state=base.get_sim_state(),
        actions=np.array(actions, dtype=np.float32).reshape(shape),
        executed_actions=(
            np.array(executed, dtype=np.float32).reshape(shape) if noise.enabled else None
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
    action: np.ndarray  # the label
    executed_action: np.ndarray  # what the env was stepped with
    sim_state: np.ndarray


class ReplayMismatch(RuntimeError):
    """A replay did not reproduce the recorded episode (the env is not deterministic)."""


def replay_episode(env: gym.Env, record: EpisodeRecord) -> Iterator[Frame]:
    """Yield (observation before the action, label, executed action, simulator state) per
    step."""
    base = env.unwrapped
    observation, _ = env.reset(options={"sim_state": record.initial_sim_state})
    for action, stepped in zip(record.actions, record.stepped_actions, strict=True):
        state = base.get_sim_state()
        yield Frame(observation, action, stepped, state)
        observation, *_ = env.step(stepped)
    if not np.array_equal(base.get_sim_state(), record.final_sim_state):
        raise ReplayMismatch(
            f"Replaying seed {record.seed} did not reproduce its final simulator state."
        )
