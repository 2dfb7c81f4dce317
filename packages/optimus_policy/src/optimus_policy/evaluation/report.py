"""Summaries of evaluation runs: success per seed with a 95% interval over seeds, and the
failed episodes counted by reason."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from optimus_policy.episodes import EpisodeResult


@dataclass(frozen=True)
class Summary:
    name: str
    episodes_per_seed: int
    seeds: list[int]
    success_per_seed: list[float]
    success_mean: float
    # None with a single seed: an interval over seeds needs at least two.
    success_ci95: tuple[float, float] | None
    latency_median_ms: float
    latency_p90_ms: float
    mean_steps_successful: float | None
    # Failed episodes by reason, most frequent first (empty in results saved before
    # evaluations recorded reasons, so that those still load).
    failures: dict[str, int] = field(default_factory=dict)
    # Mean changes of the commanded gripper per episode (optimus_envs.episode.GripperChanges);
    # None in results saved before evaluations counted them.
    gripper_changes_mean: float | None = None
    # Mean opens per episode while pinching an object away from its goal support
    # (optimus_policy.episodes.EpisodeResult.opens_away_from_support); None in older results.
    opens_away_from_support_mean: float | None = None


def summarise(name: str, results: list[EpisodeResult]) -> Summary:
    seeds = sorted({r.seed for r in results})
    rates = [float(np.mean([r.success for r in results if r.seed == s])) for s in seeds]
    mean = float(np.mean(rates))
    interval = None
    if len(rates) > 1:
        half = float(
            stats.t.ppf(0.975, len(rates) - 1) * np.std(rates, ddof=1) / np.sqrt(len(rates))
        )
        interval = (max(0.0, mean - half), min(1.0, mean + half))
    latencies = np.array([t for r in results for t in r.action_latencies_s]) * 1e3
    successful = [r.steps for r in results if r.success]
    failures = Counter(r.failure or "unknown" for r in results if not r.success)
    return Summary(
        name=name,
        episodes_per_seed=len(results) // max(len(seeds), 1),
        seeds=seeds,
        success_per_seed=rates,
        success_mean=mean,
        success_ci95=interval,
        latency_median_ms=float(np.median(latencies)) if latencies.size else float("nan"),
        latency_p90_ms=float(np.percentile(latencies, 90)) if latencies.size else float("nan"),
        mean_steps_successful=float(np.mean(successful)) if successful else None,
        failures=dict(failures.most_common()),
        gripper_changes_mean=_mean([r.gripper_changes for r in results]),
        opens_away_from_support_mean=_mean([r.opens_away_from_support for r in results]),
    )


def _mean(values: list[int]) -> float | None:
    return float(np.mean(values)) if values else None


def format_ci95(interval: tuple[float, float] | None) -> str:
    """A success interval in percent, as the tables print it."""
    if interval is None:
        return "n/a (one seed)"
    return f"[{100 * interval[0]:.1f}, {100 * interval[1]:.1f}]"


def _format_mean(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}"


def markdown(summaries: list[Summary]) -> str:
    lines = [
        "| agent | success (mean over seeds) | 95% CI | per seed "
        "| latency per action (median / p90) | steps | gripper changes "
        "| opens away from the support |",
        "|---|---:|---|---|---|---:|---:|---:|",
    ]
    for s in summaries:
        interval = format_ci95(s.success_ci95)
        per_seed = ", ".join(f"{100 * r:.0f}%" for r in s.success_per_seed)
        steps = f"{s.mean_steps_successful:.0f}" if s.mean_steps_successful else "-"
        changes = _format_mean(s.gripper_changes_mean)
        opens = _format_mean(s.opens_away_from_support_mean)
        lines.append(
            f"| {s.name} | {100 * s.success_mean:.1f}% | {interval} | {per_seed} | "
            f"{s.latency_median_ms:.2f} / {s.latency_p90_ms:.2f} ms | {steps} | {changes} "
            f"| {opens} |"
        )
    failing = [s for s in summaries if s.failures]
    if failing:
        lines += ["", "Failed episodes by reason (all seeds):", ""]
        lines += ["| agent | reason | episodes |", "|---|---|---:|"]
        for s in failing:
            lines += [f"| {s.name} | {reason} | {n} |" for reason, n in s.failures.items()]
    return "\n".join(lines)
