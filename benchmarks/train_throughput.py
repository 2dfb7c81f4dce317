"""Training throughput: samples per second per preset, data loading from a real dataset.

    uv run python benchmarks/train_throughput.py [--device cuda]

Each preset of ``optimus_transformer_gmm`` trains for a few steps at the paper's batch
size (16) through LeRobot's own pieces (dataset with ``delta_timestamps``, DataLoader,
processors, the policy's optimiser preset, gradient clipping), on a real Optimus dataset:
with two 84x84 cameras for ``30M``/``100M`` and state-only for ``lowdim`` (generated once
under ``benchmarks/data/`` if missing). ``--device cuda`` uses bf16 autocast, and
``--dtype bfloat16`` does on the CPU too (``--dtype float32 bfloat16`` gives a row for each,
and ``--batch-size 16 64`` one per batch size). Reports the
time split into data loading and the update, and the loader's own cost per sample
(``data[i]`` timed in the main process: what a worker spends, even when the workers keep
ahead of the update and the data wait is near zero), both with stock LeRobot 0.6 and with
the column-view backport that ``optimus-train`` applies (``optimus_policy.lerobot_backports``;
the training steps use the backport). ``--threads 1 2`` gives a row per intra-op thread
count, so the thread setting for a preset is chosen in one run. On a CPU it records the host's
speed before and after (``host_speed.py``), as ``policy_latency.py`` does. Writes
``benchmarks/results/train_throughput[_cuda].{json,md}``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import torch
from device_results import write_device_results
from host_speed import host_fields, host_lines, measure_host_speed

RESULTS = Path(__file__).parent / "results"
DATA = Path(__file__).parent / "data"
STEPS = {"lowdim": 200, "30M": 12, "100M": 6}
SAMPLES = {"lowdim": 400, "30M": 32, "100M": 32}  # timed data[i] calls


def dataset(cameras: bool) -> Path:
    from optimus_tamp.datagen.config import DatagenConfig
    from optimus_tamp.datagen.generate import generate

    root = DATA / ("stack_cameras_20" if cameras else "stack_state_20")
    if not (root / "meta" / "info.json").exists():
        generate(
            DatagenConfig(
                "Optimus/Stack-v0",
                20,
                root.resolve(),
                workers=2,
                camera_names=None if cameras else (),
            )
        )
    return root


def _sample_ms(data, count: int) -> float:
    """Milliseconds for one ``data[i]`` in this process: the CPU a loader worker spends
    per sample, whether or not the workers keep ahead of the update."""
    indices = np.random.default_rng(0).integers(len(data), size=count + 4)
    for index in indices[:4]:  # warm-up: file handles, decoder state
        data[int(index)]
    start = time.perf_counter()
    for index in indices[4:]:
        data[int(index)]
    return (time.perf_counter() - start) / count * 1e3


def windowed_dataset(preset: str, device: str):
    """The preset's config and the real dataset, windowed as its training reads it."""
    from lerobot.datasets.factory import resolve_delta_timestamps
    from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata

    import optimus_policy  # noqa: F401
    from optimus_policy.transformer_gmm.configuration_transformer_gmm import (
        OptimusTransformerGMMConfig,
    )

    root = dataset(cameras=preset != "lowdim")
    meta = LeRobotDatasetMetadata("optimus/Stack-v0", root=root)
    config = OptimusTransformerGMMConfig(preset=preset, device=device)
    delta_timestamps = resolve_delta_timestamps(config, meta)
    data = LeRobotDataset("optimus/Stack-v0", root=root, delta_timestamps=delta_timestamps)
    return config, meta, data


def measure(
    preset: str,
    device: str,
    dtype: str,
    batch_size: int,
    workers: int,
    threads: int,
    stock_ms: float,
) -> dict:
    from lerobot.policies.factory import make_policy, make_pre_post_processors

    torch.set_num_threads(threads)
    config, meta, data = windowed_dataset(preset, device)
    policy = make_policy(config, ds_meta=meta)
    preprocessor, _ = make_pre_post_processors(config, dataset_stats=meta.stats)
    sample_ms = _sample_ms(data, SAMPLES[preset])
    loader = torch.utils.data.DataLoader(
        data,
        batch_size=batch_size,
        shuffle=True,
        num_workers=workers,
        drop_last=True,
        persistent_workers=workers > 0,
        multiprocessing_context="spawn" if workers else None,
    )
    optimizer = config.get_optimizer_preset().build(policy.parameters())
    # What LeRobot's Accelerator does for the policy's ``dtype`` (lerobot_train.py).
    autocast = torch.autocast(
        torch.device(device).type, dtype=torch.bfloat16, enabled=dtype == "bfloat16"
    )
    policy.train()
    batches = iter(loader)
    data_times, update_times = [], []
    for step in range(STEPS[preset] + 2):
        start = time.perf_counter()
        try:
            batch = next(batches)
        except StopIteration:
            batches = iter(loader)
            batch = next(batches)
        batch = preprocessor(batch)
        loaded = time.perf_counter()
        with autocast:
            loss, _ = policy(batch)
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), config.optimizer_grad_clip_norm)
        optimizer.step()
        if device == "cuda":
            torch.cuda.synchronize()
        done = time.perf_counter()
        if step >= 2:  # warm-up: workers spawning, first allocations
            data_times.append(loaded - start)
            update_times.append(done - loaded)
    step_s = float(np.mean(data_times) + np.mean(update_times))
    return {
        "preset": preset,
        "parameters_m": sum(p.numel() for p in policy.parameters()) / 1e6,
        "batch_size": batch_size,
        "dtype": dtype,
        "threads": threads,
        "stock_sample_ms": stock_ms,
        "sample_ms": sample_ms,
        "data_s_per_step": float(np.mean(data_times)),
        "update_s_per_step": float(np.mean(update_times)),
        "samples_per_s": batch_size / step_s,
        "hours_per_100k_steps": 1e5 * step_s / 3600,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--batch-size", type=int, nargs="+", default=[16])
    parser.add_argument(
        "--dtype",
        choices=("float32", "bfloat16"),
        nargs="+",
        default=None,
        help="autocast precision of the update (default: bfloat16 on CUDA, float32 on CPU)",
    )
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--threads", type=int, nargs="+", default=[2])
    parser.add_argument("--presets", nargs="+", default=["lowdim", "30M", "100M"])
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    dtypes = args.dtype or ["bfloat16" if args.device.startswith("cuda") else "float32"]
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    from optimus_policy.lerobot_backports import use_column_view_delta_queries

    host_before = measure_host_speed() if args.device == "cpu" else None
    torch.set_num_threads(max(args.threads))
    # Stock LeRobot's loader cost first: the backport, once applied, stays for the process.
    stock_ms = {
        p: _sample_ms(windowed_dataset(p, args.device)[2], SAMPLES[p]) for p in args.presets
    }
    use_column_view_delta_queries()
    rows = [
        measure(p, args.device, dtype, batch, args.workers, threads, stock_ms[p])
        for p in args.presets
        for threads in args.threads
        for batch in args.batch_size
        for dtype in dtypes
    ]
    host_after = measure_host_speed() if args.device == "cpu" else None
    report = {"device": args.device, "rows": rows, **host_fields(host_before, host_after)}
    lines = [
        f"# Training throughput ({args.device}, {args.workers} loader workers)",
        "",
        "| preset | params | threads | batch | autocast | samples/s | loader ms/sample, "
        "stock LeRobot | loader ms/sample, column views | data s/step | update s/step "
        "| h per 100K steps |",
        "|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['preset']} | {r['parameters_m']:.1f}M | {r['threads']} | "
            f"{r['batch_size']} | {r['dtype']} | {r['samples_per_s']:.1f} | "
            f"{r['stock_sample_ms']:.2f} | {r['sample_ms']:.2f} | "
            f"{r['data_s_per_step']:.3f} | {r['update_s_per_step']:.3f} | "
            f"{r['hours_per_100k_steps']:.1f} |"
        )
    lines += host_lines(host_before, host_after)
    markdown = "\n".join(lines) + "\n"
    write_device_results(args.out, "train_throughput", args.device, report, markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
