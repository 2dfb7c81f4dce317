"""Env steps per second on one core, by observation type and number of 84x84 cameras.

    uv run python benchmarks/env_throughput.py [--steps 1000] [--env Optimus/Stack-v0]

Pins the process to one CPU and asks Mesa's llvmpipe for a single render thread, so the
figure is per core (data generation runs one env per core). Actions are uniform random in
``ee_delta_pose`` mode, so every step includes the differential-IK solve. Resets are
excluded from the step timing and reported separately. Writes
``benchmarks/results/env_throughput.{json,md}``. Target: >= 150 steps/s with two cameras.
"""

from __future__ import annotations

import os

os.environ.setdefault("LP_NUM_THREADS", "1")  # before any GL context exists
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import json
import platform
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import optimus_envs  # noqa: F401

TARGET_TWO_CAMERAS = 150.0
CONFIGS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("state", ()),
    ("pixels_agent_pos", ("front",)),
    ("pixels_agent_pos", ("front", "wrist")),
    ("pixels_agent_pos_state", ("front",)),
    ("pixels_agent_pos_state", ("front", "wrist")),
)


@dataclass(frozen=True)
class ThroughputResult:
    env_id: str
    obs_type: str
    cameras: list[str]
    image_size: int
    steps: int
    steps_per_s: float
    ms_per_step: float
    ms_per_reset: float


def measure(env_id: str, obs_type: str, cameras: tuple[str, ...], steps: int, image_size: int):
    kwargs = {"obs_type": obs_type}
    if cameras:
        kwargs["camera_names"] = list(cameras)
        kwargs["image_size"] = image_size
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    reset_times = []
    start = time.perf_counter()
    env.reset(seed=0)
    reset_times.append(time.perf_counter() - start)
    for action in actions[:20]:  # warm-up: caches, GL context, IK solver
        env.step(action)
    step_time = 0.0
    label = f"{obs_type} x{len(cameras)}"
    for action in tqdm(actions, desc=label, unit="step", leave=False):
        start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        step_time += time.perf_counter() - start
        if terminated or truncated:
            start = time.perf_counter()
            env.reset()
            reset_times.append(time.perf_counter() - start)
    env.close()
    return ThroughputResult(
        env_id,
        obs_type,
        list(cameras),
        image_size if cameras else 0,
        steps,
        steps / step_time,
        1e3 * step_time / steps,
        1e3 * float(np.mean(reset_times)),
    )


def to_markdown(results: list[ThroughputResult]) -> str:
    lines = [
        "| env | obs_type | cameras | steps/s | ms/step | ms/reset |",
        "|---|---|---|---:|---:|---:|",
    ]
    for r in results:
        cams = ", ".join(r.cameras) or "none"
        lines.append(
            f"| {r.env_id} | {r.obs_type} | {len(r.cameras)} ({cams}) | {r.steps_per_s:.0f} | "
            f"{r.ms_per_step:.2f} | {r.ms_per_reset:.1f} |"
        )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="Optimus/Stack-v0")
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--image-size", type=int, default=84)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    results = [
        measure(args.env, obs_type, cameras, args.steps, args.image_size)
        for obs_type, cameras in CONFIGS
    ]
    two_cameras = min(r.steps_per_s for r in results if len(r.cameras) == 2)
    report = {
        "benchmark": "env_throughput",
        "machine": {"cpu": platform.processor() or platform.machine(), "cores_used": 1},
        "target_two_cameras_steps_per_s": TARGET_TWO_CAMERAS,
        "two_cameras_steps_per_s": two_cameras,
        "meets_target": two_cameras >= TARGET_TWO_CAMERAS,
        "results": [asdict(r) for r in results],
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "env_throughput.json").write_text(json.dumps(report, indent=2))
    table = to_markdown(results)
    verdict = "meets" if report["meets_target"] else "MISSES"
    summary = (
        f"# Env throughput (one core)\n\n{table}\n\nTwo 84x84 cameras: {two_cameras:.0f} steps/s, "
        f"{verdict} the {TARGET_TWO_CAMERAS:.0f} steps/s target.\n"
    )
    (args.out / "env_throughput.md").write_text(summary)
    print(summary)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
