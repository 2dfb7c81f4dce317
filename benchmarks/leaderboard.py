"""The policy leaderboard: every committed ``policy_success`` result in one table and plot.

    uv run python benchmarks/leaderboard.py [--results benchmarks/results]
        [--runs docs/experiments/runs]

``policy_success.py`` writes one report per recipe and training length (the paper's
recipe at 20K-100K steps, a raised GMM floor, a faster schedule, the baselines), each in
its own ``--out`` directory. The current report stays in ``benchmarks/results/``; each
experiment's folder is committed under ``docs/experiments/runs/``, beside the notebook
entry that says why it ran. This script reads both, without evaluating anything, and
writes ``benchmarks/results/leaderboard.{json,md,png}``:

- a headline table with the best row of each method and training recipe;
- the full table, one row per method, recipe, way of acting (training weights or their
  EMA, with the gripper vote, a checkpoint average) and training length, with each row's
  most frequent failure reason (``optimus_envs.outcome``; "not recorded" for reports
  saved before the reasons were);
- the recipes trained more than once (LeRobot's ``--seed``, ``policy_success.py
  --train-seed``): each run's success and their mean, at each training length, since a
  95% interval over evaluation seeds says nothing of the spread between training runs;
- success against training steps for each of them, with the 95% intervals over
  evaluation seeds, the issue's 95% target and the TAMP expert.

Reports on different data (demos, action noise, preset, problems or seeds) are never
mixed: each such condition gets tables and a plot of its own, headed by how clean its
demos are where ``benchmarks/demo_quality.py`` measured them. A row's training facts
come from the report's ``training`` record (the run's own saved config), not from its
directory name.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import textwrap
from dataclasses import asdict, dataclass
from pathlib import Path

from optimus_policy.evaluation.report import format_ci95
from optimus_policy.train import DEFAULT_SEED

ROOT = Path(__file__).parents[1]
RESULTS = ROOT / "benchmarks" / "results"  # the current reports; the leaderboard goes here
RUNS = ROOT / "docs" / "experiments" / "runs"  # one folder per experiment's --out
TARGET = 0.95
EXPERT = "TAMP expert"
METHOD_ORDER = ("optimus_transformer_gmm", "optimus_bet", "optimus_bc_mlp", "optimus_bc_rnn")
PAPER = {"lr": 1e-4, "decay_steps": 100_000, "gmm_min_std": 1e-4, "batch_size": 16}
GMM_HEADS = ("optimus_transformer_gmm", "optimus_bc_mlp", "optimus_bc_rnn")
NAME = re.compile(r"(?P<kind>[\w]+) \((?P<preset>[\w]+)(?P<qualifiers>(, [^,()]+)*)\)")


@dataclass(frozen=True)
class Condition:
    """What a success rate is measured on; rows of different conditions never share a table."""

    demos: int
    action_noise: float
    action_noise_rotation: float | None
    preset: str
    episodes: int
    seeds: int
    tcp_relative_state: bool = False  # the state also holds each cube minus the TCP

    def title(self) -> str:
        rotation = (
            ""
            if self.action_noise_rotation is None
            else f" ({self.action_noise_rotation:g} on rotations)"
        )
        return (
            f"Optimus/Stack-v0, {self.demos} TAMP demos with action noise {self.action_noise:g}"
            f"{rotation}"
            + (
                ", cube positions relative to the TCP in the state"
                if self.tcp_relative_state
                else ""
            )
            + f", preset {self.preset}, "
            f"{self.episodes} held-out problems x {self.seeds} seeds"
        )


@dataclass(frozen=True)
class Entry:
    """One evaluated policy (or the expert) of one report."""

    method: str
    recipe: str  # how it was trained, relative to the paper's recipe
    acting: str  # how it acted: training weights or their EMA, vote, averaging
    steps: int | None  # training steps; None for the expert
    success_mean: float
    success_ci95: tuple[float, float] | None
    success_per_seed: list[float]
    source: str  # the report's markdown, relative to the results directory
    training_seed: int | None  # None for the expert
    shared_recipe: str  # the recipe without its training seed: what training runs share
    # Failed episodes by reason, most frequent first; None in reports saved before
    # optimus-eval named the reasons.
    failures: tuple[tuple[str, int], ...] | None = None

    @property
    def series(self) -> tuple[str, str, str]:
        return (self.method, self.recipe, self.acting)

    def main_failure(self) -> str:
        """The most frequent failure reason and its share of the failed episodes."""
        if self.failures is None:
            return "not recorded"
        if not self.failures:
            return "none"
        reason, count = self.failures[0]
        return f"{reason} ({count} of {sum(n for _, n in self.failures)})"


@dataclass(frozen=True)
class TrainingRuns:
    """One recipe, way of acting and training length, trained with several seeds."""

    method: str
    recipe: str  # without the training seed
    acting: str
    steps: int
    seeds: list[int]
    success: list[float]  # each run's mean over evaluation seeds, in the order of ``seeds``

    @property
    def mean(self) -> float:
        return sum(self.success) / len(self.success)


def recipe_label(kind: str, training: dict, qualifiers: list[str], seed: bool = True) -> str:
    """The ways ``training`` differs from the paper's recipe (its seed too, unless not
    ``seed``), or ``"paper"``."""
    differences = []
    if training["lr"] != PAPER["lr"]:
        differences.append(f"lr {training['lr']:g}")
    if training["scheduler"]["decay_steps"] != PAPER["decay_steps"]:
        differences.append(f"decay {training['scheduler']['decay_steps'] // 1000}K")
    floor = training.get("gmm_min_std")
    if kind in GMM_HEADS and floor not in (None, PAPER["gmm_min_std"]):
        differences.append(f"GMM floor {floor:g}")
    if training["batch_size"] != PAPER["batch_size"]:
        differences.append(f"batch {training['batch_size']}")
    if training.get("dtype") == "bfloat16":  # None: reports before it was recorded
        differences.append("bf16")
    if "all steps" in qualifiers:
        differences.append("loss on all steps")
    training_seed = training.get("seed", DEFAULT_SEED)  # reports before it was recorded
    if seed and training_seed != DEFAULT_SEED:
        differences.append(f"training seed {training_seed}")
    label = ", ".join(differences) or "paper"
    # The average never feeds back into training, but a run that keeps one is another
    # training run than one that does not, so its rows form a series of their own.
    ema = training.get("ema_decay")
    return label if ema is None else f"{label} + EMA {ema:g}"


def acting_label(qualifiers: list[str]) -> str:
    """How the policy acted: its training weights or their EMA, plus the rollout options.

    A checkpoint picked by ``optimus-select`` is labelled by that alone, whichever step and
    weights it picked, so that the picks of several training runs form one series.
    """
    if any(q.startswith("selected at step ") for q in qualifiers):
        return "checkpoint selected on other problems"
    ema = any(q.startswith("EMA ") for q in qualifiers)
    parts = ["EMA" if ema else "training weights"]
    parts += [
        q for q in qualifiers if q not in ("all steps", "no EMA") and not q.startswith("EMA ")
    ]
    return ", ".join(parts)


def entries_of(report: dict, source: str) -> list[Entry]:
    """The rows of one ``policy_success.json``."""
    entries = []
    for summary in report["summaries"]:
        ci = summary["success_ci95"]
        common = {
            "success_mean": summary["success_mean"],
            "success_ci95": None if ci is None else (ci[0], ci[1]),
            "success_per_seed": summary["success_per_seed"],
            "source": source,
            "failures": None if "failures" not in summary else tuple(summary["failures"].items()),
        }
        if summary["name"] == EXPERT:
            entries.append(
                Entry(EXPERT, "-", "-", None, **common, training_seed=None, shared_recipe="-")
            )
            continue
        match = NAME.fullmatch(summary["name"])
        if match is None:
            raise ValueError(
                f"{source}: cannot read the agent name {summary['name']!r}; expected "
                "'KIND (PRESET, qualifier, ...)' as optimus-eval writes it."
            )
        kind = match["kind"]
        qualifiers = [q for q in match["qualifiers"].split(", ") if q]
        key = kind + (" (all steps)" if "all steps" in qualifiers else "")
        if key not in report["training"]:
            raise ValueError(f"{source}: {summary['name']!r} has no training record {key!r}.")
        training = report["training"][key]
        entries.append(
            Entry(
                kind,
                recipe_label(kind, training, qualifiers),
                acting_label(qualifiers),
                training["steps"],
                **common,
                training_seed=training.get("seed", DEFAULT_SEED),
                shared_recipe=recipe_label(kind, training, qualifiers, seed=False),
            )
        )
    return entries


def repeat_key(entry: Entry) -> tuple:
    """What makes two rows the same evaluation of the same run, whichever report has them."""
    return (*entry.series, entry.steps, entry.success_mean, tuple(entry.success_per_seed))


def condition_of(report: dict) -> Condition:
    return Condition(
        report["demos"],
        report["action_noise"],
        report.get("action_noise_rotation"),
        report["preset"],
        report["episodes"],
        report["seeds"],
        report.get("tcp_relative_state", False),
    )


def report_paths(*roots: Path) -> list[Path]:
    """Every ``policy_success.json`` under ``roots``, in path order."""
    return sorted(path for root in roots for path in root.rglob("policy_success.json"))


def datasets_by_condition(*roots: Path) -> dict[Condition, set[str]]:
    """The dataset directory names each condition's reports trained on."""
    names: dict[Condition, set[str]] = {}
    for path in report_paths(*roots):
        report = json.loads(path.read_text())
        if "dataset" in report:
            names.setdefault(condition_of(report), set()).add(Path(report["dataset"]).name)
    return names


def demo_quality_lines(results: Path, datasets: set[str]) -> list[str]:
    """How clean these datasets' demos are, from ``demo_quality.json`` where it measured
    them (``benchmarks/demo_quality.py``): on Stack, cleaner demos trained more reliable
    policies, so the data belongs beside the success rates."""
    path = results / "demo_quality.json"
    measured = (
        {Path(q["root"]).name: q for q in json.loads(path.read_text())} if path.is_file() else {}
    )
    lines = []
    for q in (measured[name] for name in sorted(datasets) if name in measured):
        noise = ""
        if q["executed_deviation_translation"] is not None:
            noise = (
                f"; action noise measured {q['executed_deviation_translation']:.3f} "
                f"(rotations {q['executed_deviation_rotation']:.3f})"
            )
        lines.append(
            f"Demos (`{Path(q['root']).name}`, `demo_quality.md`): {q['replanned']} of "
            f"{q['episodes']} replanned, {q['extra_gripper_changes']} with more gripper "
            f"changes than the fewest (re-grasps){noise}."
        )
    return [*lines, ""] if lines else []


def collect(*roots: Path, base: Path | None = None) -> dict[Condition, list[Entry]]:
    """Every report under ``roots``, by condition, with exact repeats dropped.

    Each row's source is its report's markdown relative to ``base`` (by default the
    roots' common folder).
    """
    by_condition: dict[Condition, dict[tuple, tuple[tuple[bool, int], Entry]]] = {}
    reports = report_paths(*roots)
    if not reports:
        where = ", ".join(str(root) for root in roots)
        raise FileNotFoundError(
            f"No policy_success.json under {where}; run benchmarks/policy_success.py first."
        )
    base = Path(os.path.commonpath(roots)) if base is None else base
    for path in reports:
        report = json.loads(path.read_text())
        condition = condition_of(report)
        rows = by_condition.setdefault(condition, {})
        source = str(path.with_suffix(".md").relative_to(base))
        for entry in entries_of(report, source):
            # The expert, and a run's cached evaluation, can appear in several reports.
            key = repeat_key(entry)
            # Prefer the copy with failure reasons (a run evaluated again since they were
            # recorded), then the one from the report that trained fewest runs: the run's
            # own, not a later report that carried it as a peer.
            rank = (entry.failures is None, len(report["training"]))
            if key not in rows or rank < rows[key][0]:
                rows[key] = (rank, entry)
    return {
        c: sorted((entry for _, entry in rows.values()), key=_order)
        for c, rows in by_condition.items()
    }


def _order(entry: Entry) -> tuple:
    method = METHOD_ORDER.index(entry.method) if entry.method in METHOD_ORDER else len(METHOD_ORDER)
    paper_first = not entry.recipe.startswith("paper")
    return (method, paper_first, entry.recipe, entry.acting, entry.steps or 0)


def headline(entries: list[Entry]) -> list[Entry]:
    """The best row of each method and recipe (the fewer steps on a tie)."""
    best: dict[tuple[str, str], Entry] = {}
    for entry in entries:
        key = (entry.method, entry.recipe)
        held = best.get(key)
        if held is None or (entry.success_mean, -(entry.steps or 0)) > (
            held.success_mean,
            -(held.steps or 0),
        ):
            best[key] = entry
    return sorted(best.values(), key=_order)


def across_training_seeds(entries: list[Entry]) -> list[TrainingRuns]:
    """The rows of a recipe, acting and length that more than one training seed reached."""
    groups: dict[tuple[str, str, str, int], list[Entry]] = {}
    for entry in entries:
        if entry.method != EXPERT:
            key = (entry.method, entry.shared_recipe, entry.acting, entry.steps)
            groups.setdefault(key, []).append(entry)
    runs = []
    for (method, recipe, acting, steps), rows in groups.items():
        if len({row.training_seed for row in rows}) > 1:
            rows = sorted(rows, key=lambda row: row.training_seed != DEFAULT_SEED)
            seeds = [row.training_seed for row in rows]
            runs.append(
                TrainingRuns(method, recipe, acting, steps, seeds, [r.success_mean for r in rows])
            )
    return runs


def training_runs_table(runs: list[TrainingRuns]) -> list[str]:
    lines = [
        "| method | recipe | acting with | steps | mean over runs | each run (seed: success) |",
        "|---|---|---|---:|---:|---|",
    ]
    for r in runs:
        each = ", ".join(
            f"{seed}: {100 * success:.1f}%"
            for seed, success in zip(r.seeds, r.success, strict=True)
        )
        lines.append(
            f"| {r.method} | {r.recipe} | {r.acting} | {r.steps // 1000}K "
            f"| {100 * r.mean:.1f}% | {each} |"
        )
    return lines


def markdown_table(entries: list[Entry]) -> list[str]:
    lines = [
        "| method | recipe | acting with | steps | success | 95% CI | per seed "
        "| most frequent failure | results |",
        "|---|---|---|---:|---:|---|---|---|---|",
    ]
    for e in entries:
        ci = format_ci95(e.success_ci95)
        per_seed = " / ".join(f"{100 * r:.0f}" for r in e.success_per_seed)
        steps = "-" if e.steps is None else f"{e.steps // 1000}K"
        lines.append(
            f"| {e.method} | {e.recipe} | {e.acting} | {steps} | {100 * e.success_mean:.1f}% "
            f"| {ci} | {per_seed} | {e.main_failure()} | `{e.source}` |"
        )
    return lines


def plot(condition: Condition, entries: list[Entry], path: Path) -> None:
    """Success against training steps: a colour per method and recipe, dashed for the EMA.

    Rollout options (gripper vote, checkpoint averages) stay in the tables, so that each
    recipe has at most two lines.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series: dict[tuple[str, str, str], list[Entry]] = {}
    for entry in entries:
        if entry.method != EXPERT and entry.acting in ("training weights", "EMA"):
            series.setdefault(entry.series, []).append(entry)
    recipes = list(dict.fromkeys((method, recipe) for method, recipe, _ in series))
    colours = plt.get_cmap("tab10")
    figure, axis = plt.subplots(figsize=(11, 5))
    for (method, recipe, acting), points in series.items():
        points.sort(key=lambda e: e.steps or 0)
        intervals = [e.success_ci95 or (e.success_mean,) * 2 for e in points]
        axis.errorbar(
            [e.steps / 1000 for e in points],
            [100 * e.success_mean for e in points],
            yerr=[
                [100 * (e.success_mean - ci[0]) for e, ci in zip(points, intervals, strict=True)],
                [100 * (ci[1] - e.success_mean) for e, ci in zip(points, intervals, strict=True)],
            ],
            color=colours(recipes.index((method, recipe)) % 10),
            linestyle="--" if acting == "EMA" else "-",
            marker="s" if acting == "EMA" else "o",
            capsize=3,
            label=f"{method.removeprefix('optimus_')} ({recipe}; {acting})",
        )
    expert = next((e for e in entries if e.method == EXPERT), None)
    if expert is not None:
        axis.axhline(100 * expert.success_mean, color="grey", linewidth=1, label=EXPERT)
    axis.axhline(100 * TARGET, color="k", linestyle=":", linewidth=1, label="target 95%")
    axis.set(
        xlabel="training steps (thousands)",
        ylabel="success (%)",
        ylim=(-2, 105),
        # Wrapped: the longest titles are wider than the axes and would be clipped.
        title=textwrap.fill(condition.title(), 80),
    )
    axis.title.set_fontsize(9)
    axis.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--results",
        type=Path,
        default=RESULTS,
        help="the current reports and demo_quality.json; the leaderboard is written here",
    )
    parser.add_argument("--runs", type=Path, default=RUNS, help="the experiments' run folders")
    args = parser.parse_args()
    roots = (args.results.resolve(), args.runs.resolve())
    # Sources read relative to the repository, where the two default roots meet.
    conditions = collect(*roots)
    datasets = datasets_by_condition(*roots)
    lines = ["# Policy leaderboard", ""]
    lines += [
        "Generated by `benchmarks/leaderboard.py` from every `policy_success.json` under "
        "`benchmarks/results/` and `docs/experiments/runs/`. Recipe: how the run differs "
        "from the paper's (AdamW at 1e-4 decayed linearly to 1e-5 over 100K steps, batch 16, "
        "GMM scale floor 1e-4; training "
        f"seed {DEFAULT_SEED}). Acting with: the training weights or their EMA, and rollout "
        "options.",
        "",
    ]
    report = []
    for index, (condition, entries) in enumerate(conditions.items()):
        suffix = "" if index == 0 else f"_{index}"
        png = args.results / f"leaderboard{suffix}.png"
        plot(condition, entries, png)
        lines += [f"## {condition.title()}", ""]
        lines += demo_quality_lines(args.results, datasets.get(condition, set()))
        lines += ["Best row of each method and recipe:", ""]
        lines += markdown_table(headline(entries))
        runs = across_training_seeds(entries)
        if runs:
            lines += ["", "Recipes trained with more than one seed, run by run:", ""]
            lines += training_runs_table(runs)
        lines += ["", "Every row:", ""]
        lines += markdown_table(entries)
        lines += ["", f"![success against training steps]({png.name})", ""]
        report.append(
            {
                "condition": asdict(condition),
                "entries": [asdict(e) for e in entries],
                "across_training_seeds": [asdict(r) | {"mean": r.mean} for r in runs],
            }
        )
    (args.results / "leaderboard.json").write_text(json.dumps(report, indent=2))
    markdown = "\n".join(lines)
    (args.results / "leaderboard.md").write_text(markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
