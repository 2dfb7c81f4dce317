"""The policy runner that ``optimus-eval`` and its rollout workers build (evaluation.workers)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym

from optimus_policy.acting import ActingOverrides
from optimus_policy.checkpoints import LoadedPolicy, load_policy
from optimus_policy.episodes import EpisodeResult, RolloutJob
from optimus_policy.sim.envs import make_env
from optimus_policy.sim.episodes import run_policy_episode


@dataclass(frozen=True)
class PolicyRunnerSpec:
    """What a worker needs to build the policy, its processors and the env (picklable)."""

    checkpoint: Path
    device: str | None
    overrides: ActingOverrides
    env_id: str
    env_kwargs: dict = field(default_factory=dict)
    render: bool = False

    def build(self) -> PolicyRunner:
        loaded = load_policy(self.checkpoint, self.device, self.overrides)
        return PolicyRunner(loaded, make_env(self.env_id, self.env_kwargs, self.render))


@dataclass
class PolicyRunner:
    """A loaded policy and its env, rolling out one job after another."""

    loaded: LoadedPolicy
    env: gym.Env

    def run(self, job: RolloutJob) -> EpisodeResult:
        return run_policy_episode(self.env, self.loaded, job)

    def close(self) -> None:
        self.env.close()
