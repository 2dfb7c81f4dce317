"""TAMP expert success, planning time, compute per step and data-generation speed.

    uv run python benchmarks/tamp_success.py --env Optimus/Stack-v0 --episodes 200
    uv run python benchmarks/tamp_success.py --env Optimus/Stack-v0 --episodes 0 \\
        --datagen-demos 1000 --workers 2

Episodes run in parallel worker processes, one env each (``--workers``, default 2: both
cores). Reports the success rate with a 95% Wilson interval, failures grouped by reason,
the up-front plan time (median and p90), expert compute per env step, demo length and,
with ``--datagen-demos``, kept demos per hour of a real ``optimus-datagen`` run with two
84x84 cameras. Writes ``benchmarks/results/tamp_success_<Task>.{json,md,png}``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import shutil
import tempfile
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from tqdm import tqdm

from optimus_tamp.planner.config import SolverConfig

RESULTS = Path(__file__).parent / "results"
TARGETS = {  # issue targets: success rate, median plan time (s)
    "Stack": (0.95, 1.0),
    "StackThree": (0.95, None),
    "StackFour": (0.90, None),
    "StackFive": (0.90, 5.0),
    "StackAdapt": (0.90, None),
    # The paper's TAMP: 82% (PickPlace-1), 52% (Two), 40% (Three), 34% (Four).
    "PickPlace-1": (0.90, None),
    "PickPlace-19": (0.90, None),
    "PickPlace-72": (0.90, None),
    "PickPlaceTwo": (0.85, None),
    "PickPlaceFour": (0.80, None),
    "PickPlaceBins": (0.80, None),
    # The paper's TAMP: 58% on Shelf-1 (joint space), 44% (task space).
    "ShelfPick-1": (0.90, 2.0),
    "ShelfPick-19": (0.90, None),
    "ShelfPick-72": (0.90, None),
    "ShelfReceptacle": (0.90, None),
}

_EXPERT = None


def _initialise(env_id: str, budget: float, control_mode: str) -> None:
    global _EXPERT
    import gymnasium as gym

    import optimus_envs  # noqa: F401
    from optimus_tamp.execution.expert import TampExpert
    from optimus_tamp.planner.config import SolverConfig

    env = gym.make(env_id, obs_type="state", control_mode=control_mode)
    _EXPERT = TampExpert(env, SolverConfig(budget_s=budget))


def _episode(seed: int) -> dict:
    from optimus_tamp.datagen.episode import run_expert_episode

    record = run_expert_episode(_EXPERT, seed)
    return {
        "seed": seed,
        "success": record.success,
        "failure": record.failure,
        "failure_reason": record.failure_reason,
        "plan_time_s": record.extras["initial_plan_time_s"],
        "total_plan_time_s": record.plan_time_s,
        "replans": record.replans,
        "steps": record.length,
        "compute_per_step_s": record.extras["compute_time_s"] / max(record.length, 1),
        "wall_time_s": record.wall_time_s,
    }


def wilson_interval(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    if trials == 0:
        return (float("nan"), float("nan"))
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * np.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return (max(0.0, centre - half), min(1.0, centre + half))


def run_episodes(
    env_id: str, seeds: list[int], workers: int, budget: float, control_mode: str
) -> list[dict]:
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        workers, context, initializer=_initialise, initargs=(env_id, budget, control_mode)
    ) as pool:
        return list(tqdm(pool.map(_episode, seeds), total=len(seeds), desc=env_id, unit="episode"))


def run_datagen(env_id: str, demos: int, workers: int, control_mode: str) -> dict:
    import optimus_envs
    from optimus_tamp.datagen.config import DatagenConfig
    from optimus_tamp.datagen.generate import generate

    probe = optimus_envs.make(env_id)
    cameras = len(probe.unwrapped.camera_names)  # the task's default cameras, as datagen's
    probe.close()
    scratch = Path(tempfile.mkdtemp(prefix="optimus-datagen-bench-"))
    try:
        config = DatagenConfig(
            env_id=env_id,
            num_demos=demos,
            out=scratch / "dataset",
            workers=workers,
            control_mode=control_mode,
        )
        summary = generate(config)
        return {
            "kept": summary.kept,
            "attempted": summary.attempted,
            "wall_time_s": summary.wall_time_s,
            "demos_per_hour": summary.demos_per_hour,
            "workers": workers,
            "cameras": cameras,
            "image_size": 84,
        }
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def summarise(env_id: str, episodes: list[dict]) -> dict:
    successes = sum(e["success"] for e in episodes)
    plan_times = np.array([e["plan_time_s"] for e in episodes])
    successful = [e for e in episodes if e["success"]]
    return {
        "env_id": env_id,
        "episodes": len(episodes),
        "success_rate": successes / max(len(episodes), 1),
        "success_ci95": wilson_interval(successes, len(episodes)),
        "failures": dict(Counter(e["failure_reason"] for e in episodes if not e["success"])),
        "failure_examples": {
            e["failure_reason"]: f"seed {e['seed']}: {e['failure']}"
            for e in episodes
            if not e["success"]
        },
        "plan_time_median_s": float(np.median(plan_times)),
        "plan_time_p90_s": float(np.percentile(plan_times, 90)),
        "replans_mean": float(np.mean([e["replans"] for e in episodes])),
        "expert_compute_per_step_ms": 1e3
        * float(np.mean([e["compute_per_step_s"] for e in episodes])),
        "demo_length_mean": float(np.mean([e["steps"] for e in successful]))
        if successful
        else None,
        "demo_length_max": int(max(e["steps"] for e in successful)) if successful else None,
    }


def to_markdown(report: dict) -> str:
    lines = [
        f"# TAMP expert on {report['env_id']} ({report.get('control_mode', 'ee_delta_pose')})",
        "",
        "| metric | value | target |",
        "|---|---|---|",
    ]
    task = report["env_id"].split("/")[-1].removesuffix("-v0")
    success_target, time_target = TARGETS.get(task, (None, None))
    if "success_rate" in report:
        low, high = report["success_ci95"]
        success = f"{100 * report['success_rate']:.1f}% [{100 * low:.1f}, {100 * high:.1f}]"
        plan = f"{report['plan_time_median_s']:.2f} s / {report['plan_time_p90_s']:.2f} s"
        length = f"{report['demo_length_mean']:.0f} / {report['demo_length_max']} steps"
        lines += [
            f"| success, 95% CI ({report['episodes']} episodes) | {success} | "
            + (f">= {100 * success_target:.0f}%" if success_target else "")
            + " |",
            f"| plan time median / p90 | {plan} | "
            + (f"<= {time_target:.0f} s median" if time_target else "")
            + " |",
            f"| replans per episode | {report['replans_mean']:.2f} | |",
            f"| expert compute per env step | {report['expert_compute_per_step_ms']:.2f} ms | |",
            f"| demo length mean / max | {length} | |",
        ]
        lines += [f"| failures: {r} | {n} | |" for r, n in sorted(report["failures"].items())]
    if "datagen" in report:
        d = report["datagen"]
        lines.append(
            f"| datagen ({d['kept']} kept, {d['workers']} workers, {d.get('cameras', 2)} x "
            "84x84 cameras) | "
            f"{d['demos_per_hour']:.0f} demos/h ({d['wall_time_s'] / 60:.1f} min) | "
            + ("1000 in < 1 h" if task == "Stack" else "")
            + " |"
        )
    return "\n".join(lines) + "\n"


def plot(report: dict, episodes: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (left, right) = plt.subplots(1, 2, figsize=(9, 3.2))
    plan_times = [e["plan_time_s"] for e in episodes]
    left.hist(plan_times, bins=30, color="#4477aa")
    left.axvline(report["plan_time_median_s"], color="k", linestyle="--", label="median")
    left.set(xlabel="up-front plan time (s)", ylabel="episodes", title=report["env_id"])
    left.legend()
    lengths = [e["steps"] for e in episodes if e["success"]]
    right.hist(lengths, bins=30, color="#66aa55")
    right.set(
        xlabel="demo length (steps at 20 Hz)", title=f"success {100 * report['success_rate']:.1f}%"
    )
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed-start", type=int, default=10_000)
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument(
        "--budget",
        type=float,
        default=None,
        help="planning budget (s) up to two objects; each further object adds 2.5 s "
        "(default: the env's recommended budget, else 5)",
    )
    parser.add_argument(
        "--control-mode",
        default="ee_delta_pose",
        choices=("ee_delta_pose", "joint_delta_position"),
        help="the env's action space the expert acts in (reports for joint control get a "
        "_joint suffix)",
    )
    parser.add_argument("--datagen-demos", type=int, default=0)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    if args.budget is None:
        from optimus_envs import recommended_plan_budget

        args.budget = recommended_plan_budget(args.env) or SolverConfig().budget_s
    task = args.env.split("/")[-1].removesuffix("-v0")
    args.out.mkdir(parents=True, exist_ok=True)
    suffix = "_joint" if args.control_mode == "joint_delta_position" else ""
    stem = args.out / f"tamp_success_{task}{suffix}"
    report: dict = {
        "env_id": args.env,
        "workers": args.workers,
        "budget_s": args.budget,
        "control_mode": args.control_mode,
    }
    report["budget_per_object_s"] = SolverConfig().budget_per_object_s
    if (stem.with_suffix(".json")).exists():
        report |= {
            k: v
            for k, v in json.loads(stem.with_suffix(".json").read_text()).items()
            if k not in report
        }
    if args.episodes:
        seeds = list(range(args.seed_start, args.seed_start + args.episodes))
        started = time.perf_counter()
        episodes = run_episodes(args.env, seeds, args.workers, args.budget, args.control_mode)
        report |= summarise(args.env, episodes)
        report["seed_start"] = args.seed_start
        report["wall_time_s"] = time.perf_counter() - started
        plot(report, episodes, stem.with_suffix(".png"))
    if args.datagen_demos:
        report["datagen"] = run_datagen(
            args.env, args.datagen_demos, args.workers, args.control_mode
        )
    stem.with_suffix(".json").write_text(json.dumps(report, indent=2))
    markdown = to_markdown(report)
    stem.with_suffix(".md").write_text(markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
