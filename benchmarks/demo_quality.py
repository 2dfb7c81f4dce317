"""How clean the demos of generated datasets are, side by side.

    uv run python benchmarks/demo_quality.py [--datasets ROOT ...]

For each Optimus dataset (by default every one under ``benchmarks/data/``): how many of its
demos the expert replanned, the gripper changes per demo and how many demos made more
than the fewest (the re-grasps), demo and path lengths, and the action noise actually
applied (the spread of ``executed_action`` about ``action``). It reads the datasets only
(``optimus_tamp.datagen.quality``), so it takes seconds. Writes
``benchmarks/results/demo_quality.{json,md,png}``.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

HERE = Path(__file__).parent
RESULTS, DATA = HERE / "results", HERE / "data"


def _dataset_roots(given: list[Path] | None) -> list[Path]:
    if given:
        return given
    roots = sorted(p.parent.parent for p in DATA.glob("*/meta/info.json"))
    if not roots:
        raise FileNotFoundError(
            f"No datasets under {DATA}; pass --datasets ROOT ..., or generate one first "
            "(benchmarks/policy_success.py does)."
        )
    return roots


def _noise(quality) -> str:
    if quality.settings is not None:
        rotation = quality.settings["action_noise_rotation"]
        recorded = quality.settings["action_noise"]
        return f"{recorded:g} / {recorded if rotation is None else rotation:g}"
    return "not recorded"


def _deviation(quality) -> str:
    if quality.executed_deviation_arm is None:
        return "-"
    if quality.executed_deviation_translation is None:  # joint actions
        return f"{quality.executed_deviation_arm:.3f} (joints)"
    translation = quality.executed_deviation_translation
    return f"{translation:.3f} / {quality.executed_deviation_rotation:.3f}"


def _table(qualities: list) -> list[str]:
    lines = [
        "| dataset | demos (validation) | noise set (translation / rotation) | noise measured "
        "| replanned | gripper changes: demos per count | more than the fewest | mean length "
        "(p90) | path length mean / max | median plan time |",
        "|---|---:|---|---|---:|---|---:|---:|---:|---:|",
    ]
    for q in qualities:
        changes = ", ".join(f"{k}: {v}" for k, v in q.gripper_changes.items())
        lines.append(
            f"| {Path(q.root).name} | {q.episodes} ({q.validation_episodes}) | {_noise(q)} | "
            f"{_deviation(q)} | {q.replanned} ({100 * q.replanned / q.episodes:.1f}%) | "
            f"{changes} | {q.extra_gripper_changes} "
            f"({100 * q.extra_gripper_changes / q.episodes:.1f}%) | {q.length_mean:.1f} "
            f"({q.length_p90:.0f}) | {q.path_length_mean_m:.2f} / {q.path_length_max_m:.2f} m | "
            f"{q.plan_time_median_s:.3f} s |"
        )
    return lines


def _plot(qualities: list, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = [Path(q.root).name for q in qualities]
    replanned = [100 * q.replanned / q.episodes for q in qualities]
    extra = [100 * q.extra_gripper_changes / q.episodes for q in qualities]
    positions = np.arange(len(names))
    figure, axis = plt.subplots(figsize=(max(6.0, 1.6 * len(names) + 2), 4.0))
    axis.bar(positions - 0.2, replanned, 0.4, label="replanned")
    axis.bar(positions + 0.2, extra, 0.4, label="more gripper changes than the fewest")
    axis.set_xticks(positions, names, rotation=20, ha="right", fontsize=8)
    axis.set_ylabel("% of the dataset's demos")
    axis.set_title("How clean the demos are")
    axis.set_ylim(0.0, 1.4 * max(*replanned, *extra, 1.0))  # room for the legend
    axis.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--datasets", type=Path, nargs="+", default=None, help="dataset roots")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    from optimus_tamp.datagen.quality import measure_demo_quality

    roots = _dataset_roots(args.datasets)
    qualities = [measure_demo_quality(root) for root in tqdm(roots, desc="datasets")]
    args.out.mkdir(parents=True, exist_ok=True)
    report = [asdict(q) for q in qualities]
    (args.out / "demo_quality.json").write_text(json.dumps(report, indent=2))
    lines = ["# How clean the demos are", "", *_table(qualities)]
    (args.out / "demo_quality.md").write_text("\n".join(lines) + "\n")
    _plot(qualities, args.out / "demo_quality.png")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
