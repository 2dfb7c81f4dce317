"""Rollouts spread over worker processes (``optimus-eval --workers N``).

Every episode of the protocol is independent: it starts from a saved simulator state,
reseeds torch with its seed and resets the agent. So the episodes can run in any order,
on any process, and give the same results; ``--workers N`` splits them over N spawned
processes, each with its own env and its own copy of the agent, built once from a
picklable :class:`RunnerSpec` (the policy's is :class:`optimus_policy.sim.runners.
PolicyRunnerSpec`; the root CLI's TAMP expert brings its own). Results come back in the
order of the jobs, so ``eval.json`` is the same whatever N is.

Each worker acts on ``threads_per_worker`` CPU threads, so that N workers share the
cores instead of oversubscribing them. The latencies are measured inside the workers:
with workers sharing the memory bus they run slower than one process alone, so quote the
latency of a ``--workers 1`` run (the default).
"""

from __future__ import annotations

import multiprocessing
import queue
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Protocol

import torch
from tqdm import tqdm

from optimus_policy.episodes import EpisodeResult, RolloutJob
from optimus_policy.errors import ConfigError


class Runner(Protocol):
    """An agent and its env, rolling out one job after another."""

    def run(self, job: RolloutJob) -> EpisodeResult: ...

    def close(self) -> None: ...


class RunnerSpec(Protocol):
    """How to build a :class:`Runner`; picklable, so that spawned workers can build one."""

    def build(self) -> Runner: ...


def run_jobs(
    spec: RunnerSpec,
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
    spec: RunnerSpec,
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
