"""Orchestrate TAMP data generation: plan, filter, render, merge. Resumable at any point.

Work happens in ``<out>.datagen/`` next to the output:

1. **Plan shards** (``plan/shard-NNNNN``): seeds ``seed + i`` in fixed chunks; each chunk is
   run by the expert without cameras and committed atomically (npz + JSON).
2. **Filter**: in shard order, successful in-workspace episodes are pooled until the
   path-length filter (fit on that pool) keeps ``num_demos``; the first ``num_demos`` kept, in
   seed order, are the dataset. The stopping shard depends only on the seeds, never on how
   many workers ran or which finished first.
3. **Render shards** (``render/shard-NNNNN``): kept episodes replayed with cameras into
   finalised LeRobot datasets, each committed atomically. A shard whose seeds do not match
   (for example after ``num_demos`` changed) is rebuilt.
4. **Merge** with LeRobot's ``aggregate_datasets`` into a temporary root, add per-episode
   ``gen/*`` columns to the episodes parquet, record the settings in
   ``datagen_config.json``, and rename it to ``out``. ``datagen_summary.json``, written
   last, marks it finished; a rerun on a finished dataset with other settings fails.

Killing the process at any moment loses at most the shards in flight; rerunning the same
command skips every committed shard, so nothing is lost or duplicated.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import time
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from optimus_envs.dataset_schema import EPISODE_COLUMNS, TRAIN_SPLIT, VALIDATION_SPLIT
from optimus_tamp.datagen import worker
from optimus_tamp.datagen.atomic import TEMP_PREFIX, remove_stale_temporaries
from optimus_tamp.datagen.config import (
    DatagenConfig,
    check_dataset_settings,
    check_or_write_identity,
    write_dataset_settings,
)
from optimus_tamp.datagen.episode import EpisodeRecord
from optimus_tamp.datagen.filters import PathLengthFilter
from optimus_tamp.datagen.records import load_records
from optimus_tamp.errors import DatasetConflictError, DemoShortfallError

HDF5_NAME = "robomimic.hdf5"
SUMMARY_NAME = "datagen_summary.json"


@dataclass
class DatagenSummary:
    env_id: str
    output: str
    requested: int
    attempted: int = 0
    succeeded: int = 0
    failures: dict[str, int] = field(default_factory=dict)
    removed_workspace: int = 0
    removed_path_length: int = 0
    path_length_threshold_m: float = float("nan")
    kept: int = 0
    train_episodes: int = 0
    validation_episodes: int = 0
    plan_time_median_s: float = float("nan")
    plan_time_p90_s: float = float("nan")
    demo_length_mean: float = float("nan")
    # Of the kept demos: how many the expert replanned, and their mean gripper changes.
    kept_replanned: int = 0
    kept_gripper_changes_mean: float = float("nan")
    wall_time_s: float = 0.0
    demos_per_hour: float = float("nan")
    resumed_shards: int = 0

    def table(self) -> str:
        rows = [
            ("env", self.env_id),
            ("episodes attempted", self.attempted),
            (
                "TAMP successes",
                f"{self.succeeded} ({100 * self.succeeded / max(self.attempted, 1):.1f}%)",
            ),
            *((f"  failed: {reason}", n) for reason, n in sorted(self.failures.items())),
            ("removed: left the workspace", self.removed_workspace),
            ("removed: path length > mean + 2 sd", self.removed_path_length),
            ("kept (requested)", f"{self.kept} ({self.requested})"),
            ("train / validation", f"{self.train_episodes} / {self.validation_episodes}"),
            (
                "plan time median / p90",
                f"{self.plan_time_median_s:.2f} s / {self.plan_time_p90_s:.2f} s",
            ),
            ("mean demo length", f"{self.demo_length_mean:.0f} steps"),
            ("kept demos the expert replanned", self.kept_replanned),
            ("gripper changes per kept demo", f"{self.kept_gripper_changes_mean:.2f}"),
            ("wall time", f"{self.wall_time_s:.1f} s"),
            ("kept demos per hour", f"{self.demos_per_hour:.0f}"),
            ("shards reused from a previous run", self.resumed_shards),
            ("dataset", self.output),
        ]
        width = max(len(str(k)) for k, _ in rows)
        lines = [f"| {'item'.ljust(width)} | value |", f"|{'-' * (width + 2)}|---|"]
        return "\n".join([*lines, *(f"| {str(k).ljust(width)} | {v} |" for k, v in rows)])


class Executor:
    """Runs worker tasks in-process (one worker) or in spawned, long-lived processes.

    Workers start on the first task, so a fully resumed run never pays for them.
    """

    def __init__(self, config: DatagenConfig) -> None:
        self.config = config
        self.pool: ProcessPoolExecutor | None = None
        self.started = False

    def submit(self, fn: Callable, *args) -> Future:
        if not self.started:
            self.started = True
            if self.config.workers > 1:
                self.pool = ProcessPoolExecutor(
                    max_workers=self.config.workers,
                    mp_context=multiprocessing.get_context("spawn"),
                    initializer=worker.initialise,
                    initargs=(self.config,),
                )
            else:
                worker.initialise(self.config)
        if self.pool is not None:
            return self.pool.submit(fn, *args)
        future: Future = Future()
        future.set_result(fn(*args))
        return future

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)


def _shard_name(index: int) -> str:
    return f"shard-{index:05d}"


def generate(config: DatagenConfig) -> DatagenSummary:
    """Generate (or finish generating) ``config.num_demos`` kept demos into ``config.out``."""
    started = time.perf_counter()
    summary = DatagenSummary(config.env_id, str(config.out), config.num_demos)
    if _is_complete_dataset(config.out) and not config.work_dir.exists():
        return _existing_summary(config, summary)
    if config.out.exists() and not config.work_dir.exists():
        raise DatasetConflictError(
            f"{config.out} exists but is not a finished Optimus dataset; choose another --out "
            "or delete it."
        )
    check_or_write_identity(config)
    plan_dir, render_dir = config.work_dir / "plan", config.work_dir / "render"
    for directory in (plan_dir, render_dir, config.work_dir):
        directory.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(directory)

    executor = Executor(config)
    try:
        kept = _plan_phase(config, plan_dir, summary, executor)
        kept_records = _kept_records(plan_dir, kept, config)
        summary.kept_replanned = sum(r.replans > 0 for r in kept_records)
        summary.kept_gripper_changes_mean = float(
            np.mean([r.gripper_changes for r in kept_records])
        )
        validation = _validation_indices(len(kept_records), config)
        _render_phase(config, render_dir, kept_records, summary, executor)
        _merge(config, render_dir, kept_records, validation)
    finally:
        executor.close()
    summary.kept = len(kept)
    summary.validation_episodes = len(validation)
    summary.train_episodes = summary.kept - summary.validation_episodes
    summary.wall_time_s = time.perf_counter() - started
    summary.demos_per_hour = 3600.0 * summary.kept / max(summary.wall_time_s, 1e-9)
    (config.out / SUMMARY_NAME).write_text(json.dumps(summary.__dict__, indent=2))
    shutil.rmtree(config.work_dir, ignore_errors=True)
    return summary


def _plan_phase(
    config: DatagenConfig, plan_dir: Path, summary: DatagenSummary, executor: Executor
) -> list[dict]:
    """Plan shards in seed order until the filters keep enough demos; the kept summaries."""
    size = config.plan_shard_size
    max_shards = -(-config.attempt_limit // size)
    summaries: dict[int, list[dict]] = {}
    for index in range(max_shards):
        path = plan_dir / _shard_name(index)
        if path.exists():
            summaries[index] = [worker.summarise(r, config) for r in load_records(path)]
    summary.resumed_shards = len(summaries)
    in_flight: dict[Future, int] = {}
    next_shard = 0
    progress = tqdm(total=config.num_demos, desc=f"plan {config.env_id}", unit="demo")
    stop_at: int | None = None
    try:
        while stop_at is None:
            stop_at, kept = _stopping_shard(summaries, config)
            progress.n = min(len(kept), config.num_demos)
            progress.refresh()
            if stop_at is not None:
                break
            while next_shard < max_shards and (
                next_shard in summaries or len(in_flight) < 2 * config.workers
            ):
                if next_shard not in summaries and next_shard not in in_flight.values():
                    seeds = [config.seed + next_shard * size + k for k in range(size)]
                    future = executor.submit(
                        worker.plan_shard, seeds, plan_dir / _shard_name(next_shard)
                    )
                    in_flight[future] = next_shard
                next_shard += 1
            if not in_flight:
                _fill_summary(summary, [s for v in summaries.values() for s in v], config)
                raise DemoShortfallError(
                    f"Only {len(kept)} of {config.num_demos} demos passed the filters after "
                    f"{summary.attempted} episodes (the --max-episodes limit); failures by "
                    f"reason: {summary.failures}, left the workspace: "
                    f"{summary.removed_workspace}. Raise --max-episodes or --plan-budget."
                )
            done, _ = wait(in_flight, return_when="FIRST_COMPLETED")
            for future in done:
                summaries[in_flight.pop(future)] = future.result()
    finally:
        progress.close()
    # Let shards still running finish and commit: a later, larger run can use them.
    if in_flight:
        wait(in_flight)
    _fill_summary(summary, [s for index in range(stop_at + 1) for s in summaries[index]], config)
    return kept


def _stopping_shard(
    summaries: dict[int, list[dict]], config: DatagenConfig
) -> tuple[int | None, list[dict]]:
    """The first shard prefix whose filtered pool holds ``num_demos``, and that pool's kept."""
    pool: list[dict] = []
    kept: list[dict] = []
    index = 0
    while index in summaries:
        pool += [s for s in summaries[index] if s["success"] and s["in_workspace"]]
        if pool:
            length_filter = PathLengthFilter.fit(
                [s["path_length"] for s in pool], config.length_sigmas
            )
            kept = [s for s in pool if length_filter.keeps(s["path_length"])]
            if len(kept) >= config.num_demos:
                return index, kept[: config.num_demos]
        index += 1
    return None, kept


def _fill_summary(summary: DatagenSummary, used: list[dict], config: DatagenConfig) -> None:
    summary.attempted = len(used)
    successes = [s for s in used if s["success"]]
    summary.succeeded = len(successes)
    for s in used:
        if not s["success"]:
            kind = s["failure_reason"] or "unknown"
            summary.failures[kind] = summary.failures.get(kind, 0) + 1
    in_box = [s for s in successes if s["in_workspace"]]
    summary.removed_workspace = len(successes) - len(in_box)
    if in_box:
        length_filter = PathLengthFilter.fit(
            [s["path_length"] for s in in_box], config.length_sigmas
        )
        summary.path_length_threshold_m = length_filter.threshold
        summary.removed_path_length = sum(not length_filter.keeps(s["path_length"]) for s in in_box)
    plan_times = [s["plan_time_s"] for s in used]
    if plan_times:
        summary.plan_time_median_s = float(np.median(plan_times))
        summary.plan_time_p90_s = float(np.percentile(plan_times, 90))
    if successes:
        summary.demo_length_mean = float(np.mean([s["length"] for s in successes]))


def _kept_records(plan_dir: Path, kept: list[dict], config: DatagenConfig) -> list[EpisodeRecord]:
    wanted = {s["seed"] for s in kept}
    size = config.plan_shard_size
    shards = sorted({(s["seed"] - config.seed) // size for s in kept})
    records = [
        r
        for index in shards
        for r in load_records(plan_dir / _shard_name(index))
        if r.seed in wanted
    ]
    return sorted(records, key=lambda r: r.seed)


def _validation_indices(count: int, config: DatagenConfig) -> set[int]:
    if config.validation_fraction == 0 or count < 2:
        return set()
    size = max(1, round(count * config.validation_fraction))
    rng = np.random.default_rng(config.seed)
    return {int(i) for i in rng.choice(count, size=size, replace=False)}


def _render_phase(
    config: DatagenConfig,
    render_dir: Path,
    records: list[EpisodeRecord],
    summary: DatagenSummary,
    executor: Executor,
) -> None:
    size = config.render_shard_size
    chunks = [records[i : i + size] for i in range(0, len(records), size)]
    pending: dict[Future, int] = {}
    progress = tqdm(total=len(records), desc=f"render {config.env_id}", unit="demo")
    for index, chunk in enumerate(chunks):
        path = render_dir / _shard_name(index)
        seeds = [r.seed for r in chunk]
        if path.exists() and json.loads((path / "manifest.json").read_text())["seeds"] == seeds:
            progress.update(len(chunk))
            summary.resumed_shards += 1
            continue
        pending[executor.submit(worker.render_shard, index, chunk, path)] = len(chunk)
    for index in range(len(chunks), 10**6):  # shards of an earlier, larger request
        stale = render_dir / _shard_name(index)
        if not stale.exists():
            break
        shutil.rmtree(stale)
    try:
        while pending:
            done, _ = wait(pending, return_when="FIRST_COMPLETED")
            for future in done:
                future.result()
                progress.update(pending.pop(future))
    finally:
        progress.close()


def _merge(
    config: DatagenConfig, render_dir: Path, kept_records: list[EpisodeRecord], validation: set[int]
) -> None:
    from lerobot.datasets.aggregate import aggregate_datasets

    shards = sorted(p for p in render_dir.iterdir() if p.name.startswith("shard-"))
    staging = config.work_dir / f"{TEMP_PREFIX}merged"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    root = staging / "dataset"
    aggregate_datasets(
        repo_ids=[f"{config.dataset_repo_id}-{p.name}" for p in shards],
        aggr_repo_id=config.dataset_repo_id,
        roots=[p / "dataset" for p in shards],
        aggr_root=root,
        # Appending every shard's video to one growing mp4 re-muxes it each time (3.5 s a
        # shard at 1000 demos); one file per shard is just a copy, and LeRobot reads both.
        concatenate_videos=False,
    )
    _add_episode_columns(root, kept_records, validation, config)
    if config.write_hdf5:
        from optimus_tamp.datagen.hdf5 import merge_demo_files

        merge_demo_files(
            [p / "demos.hdf5" for p in shards],
            root / HDF5_NAME,
            config.env_id,
            config.env_kwargs(config.dataset_obs_type),
            validation,
        )
    write_dataset_settings(config, root)
    if config.out.exists():
        shutil.rmtree(config.out)
    config.out.parent.mkdir(parents=True, exist_ok=True)
    os.rename(root, config.out)


def _add_episode_columns(
    root: Path, records: list[EpisodeRecord], validation: set[int], config
) -> None:
    """Per-episode generation metadata as ``gen/*`` columns of the episodes parquet.

    LeRobot rewrites ``info.json`` (dropping unknown keys), but extra episode columns
    survive loading and merging, and show up in ``dataset.meta.episodes``.
    """
    import pandas as pd

    env_kwargs = json.dumps(config.env_kwargs(config.dataset_obs_type), sort_keys=True)
    columns = EPISODE_COLUMNS
    by_index = {
        i: {
            columns.seed: r.seed,
            columns.split: VALIDATION_SPLIT if i in validation else TRAIN_SPLIT,
            columns.env_id: config.env_id,
            columns.env_kwargs: env_kwargs,
            columns.datagen_seed: config.seed,
            columns.plan_time_s: r.plan_time_s,
            columns.plan_cost: r.plan_cost,
            columns.replans: r.replans,
            columns.skeleton: json.dumps(list(r.skeleton)),
            columns.path_length_m: r.path_length,
        }
        for i, r in enumerate(records)
    }
    for path in sorted((root / "meta" / "episodes").rglob("*.parquet")):
        frame = pd.read_parquet(path)
        extra = pd.DataFrame([by_index[int(i)] for i in frame["episode_index"]], index=frame.index)
        pd.concat([frame, extra], axis=1).to_parquet(path, index=False)


def _is_complete_dataset(path: Path) -> bool:
    return (path / "meta" / "info.json").is_file() and (path / SUMMARY_NAME).is_file()


def _existing_summary(config: DatagenConfig, summary: DatagenSummary) -> DatagenSummary:
    previous = json.loads((config.out / SUMMARY_NAME).read_text())
    if previous["env_id"] != config.env_id or previous["requested"] != config.num_demos:
        raise DatasetConflictError(
            f"{config.out} already holds a finished dataset of {previous['requested']} "
            f"{previous['env_id']} demos; choose another --out."
        )
    check_dataset_settings(config, config.out)
    if config.write_hdf5 and not (config.out / HDF5_NAME).is_file():
        raise DatasetConflictError(
            f"{config.out} already holds a finished dataset without {HDF5_NAME}; --format hdf5 "
            "writes it only while generating: choose another --out, or delete it to regenerate."
        )
    summary.__dict__.update(previous)
    return summary
