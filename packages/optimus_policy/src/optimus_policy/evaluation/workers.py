"""Rollouts spread over worker processes (``optimus-eval --workers N``).

Every episode of the protocol is independent: it starts from a saved simulator state,
reseeds torch with its seed and resets the policy's window. So the episodes can run in
any order, on any process, and give the same results; ``--workers N`` splits them over
N spawned processes, each with its own env and its own copy of the policy (or TAMP
expert), loaded once. Results come back in the order of the jobs, so ``eval.json`` is
the same whatever N is.

Each worker acts on ``threads_per_worker`` CPU threads, so that N workers share the
cores instead of oversubscribing them. The latency figures are measured inside the
workers: with workers sharing the memory bus they run slower than one process alone, so
quote the latency of a ``--workers 1`` run (the default).
"""

from __future__ import annotations

import multiprocessing
import queue
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np
import torch
from tqdm import tqdm

from optimus_policy.acting import ActingOverrides
from optimus_policy.errors import ConfigError
from optimus_policy.evaluation.rollout import EpisodeResult, run_expert_episode, run_policy_episode

if TYPE_CHECKING:
    import gymnasium as gym

    from optimus_policy.checkpoints import LoadedPolicy
    from optimus_tamp.execution.expert import TampExpert


@dataclass(frozen=True)
class RolloutJob:
    """One episode: a held-out problem's initial state, rolled out with one seed."""

    episode_index: int
    seed: int
    sim_state: np.ndarray
    record_video: bool


class Runner(Protocol):
    def run(self, job: RolloutJob) -> EpisodeResult: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class PolicyRunnerSpec:
    """What a worker needs to build the policy, its processors and the env (picklable)."""

    checkpoint: Path
    device: str | None
    overrides: ActingOverrides
    env_id: str
    env_kwargs: dict = field(default_factory=dict)
    render: bool = False

    def build(self) -> Runner:
        from optimus_policy.checkpoints import load_policy
        from optimus_policy.evaluation.cli import make_env

        loaded = load_policy(self.checkpoint, self.device, self.overrides)
        return PolicyRunner(loaded, make_env(self.env_id, self.env_kwargs, self.render))


@dataclass
class PolicyRunner:
    loaded: LoadedPolicy
    env: gym.Env

    def run(self, job: RolloutJob) -> EpisodeResult:
        return run_policy_episode(
            self.env,
            self.loaded.policy,
            self.loaded.preprocessor,
            self.loaded.postprocessor,
            job.sim_state,
            job.seed,
            job.episode_index,
            job.record_video,
        )

    def close(self) -> None:
        self.env.close()


@dataclass(frozen=True)
class ExpertRunnerSpec:
    """What a worker needs to build the TAMP expert on a state-only env (picklable)."""

    env_id: str
    env_kwargs: dict = field(default_factory=dict)
    render: bool = False

    def build(self) -> Runner:
        from optimus_policy.evaluation.cli import make_env
        from optimus_tamp.execution.expert import TampExpert

        return ExpertRunner(TampExpert(make_env(self.env_id, self.env_kwargs, self.render)))


@dataclass
class ExpertRunner:
    expert: TampExpert

    def run(self, job: RolloutJob) -> EpisodeResult:
        return run_expert_episode(
            self.expert, job.sim_state, job.seed, job.episode_index, job.record_video
        )

    def close(self) -> None:
        self.expert.close()


def run_jobs(
    spec: PolicyRunnerSpec | ExpertRunnerSpec,
    jobs: Sequence[RolloutJob],
    workers: int,
    threads_per_worker: int,
    desc: str,
    local: Runner | None = None,
) -> list[EpisodeResult]:
    """Every job's result, in job order, from this process or from ``workers`` processes.

    With one worker the jobs run here, on ``local`` when given (reused, not closed) or on
    a runner built from ``spec``; with more, each worker builds its own from ``spec``.
    """
    if workers < 1:
        raise ConfigError(f"--workers must be at least 1, got {workers}.")
    if workers == 1 or len(jobs) <= 1:
        runner = local if local is not None else spec.build()
        results = [runner.run(job) for job in tqdm(jobs, desc=desc, unit="episode")]
        if local is None:
            runner.close()
        return results
    workers = min(workers, len(jobs))
    shares = [list(range(w, len(jobs), workers)) for w in range(workers)]
    context = multiprocessing.get_context("spawn")  # fork would copy torch's thread pools
    with context.Manager() as manager, ProcessPoolExecutor(workers, mp_context=context) as pool:
        progress = manager.Queue()
        futures = [
            pool.submit(_run_share, spec, [jobs[i] for i in share], threads_per_worker, progress)
            for share in shares
        ]
        with tqdm(total=len(jobs), desc=f"{desc} ({workers} workers)", unit="episode") as bar:
            while bar.n < len(jobs):
                for future in futures:
                    if future.done() and future.exception() is not None:
                        raise future.exception()
                try:
                    progress.get(timeout=0.5)
                except queue.Empty:
                    continue
                bar.update()
        results: list[EpisodeResult | None] = [None] * len(jobs)
        for share, future in zip(shares, futures, strict=True):
            for index, result in zip(share, future.result(), strict=True):
                results[index] = result
    return results


def _run_share(
    spec: PolicyRunnerSpec | ExpertRunnerSpec,
    jobs: list[RolloutJob],
    threads: int,
    progress,
) -> list[EpisodeResult]:
    torch.set_num_threads(threads)
    runner = spec.build()
    results = []
    for job in jobs:
        results.append(runner.run(job))
        progress.put(1)
    runner.close()
    return results
