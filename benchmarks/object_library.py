"""Object library build time (cold and cached) and the validated-grasp distribution.

    uv run python benchmarks/object_library.py --workers 2
    uv run python benchmarks/object_library.py --shelf --workers 1

The cold build runs ``optimus-objects build``'s code on an empty cache (a temporary
``OPTIMUS_CACHE_DIR``): CoACD for every non-convex object, antipodal sampling and MuJoCo
validation of grasps until 64 hold per object. The cached build then loads everything
from that cache. Writes ``benchmarks/results/object_library.{json,md,png}``: timings, per
category convex parts and validated grasps, and a histogram of validated grasps per object
and of grasp approach directions.

``--shelf`` surveys the shelf grasp sets instead (horizontal approaches validated under the
board above, :data:`~optimus_envs.objects.build.SHELF_GRASP_SETTINGS`) in the normal cache:
decompositions are reused from it (built first where missing, timed apart), and each
object's shelf set is built unless cached (each row says which). It writes
``benchmarks/results/object_library_shelf.{json,md}``: per object the validated shelf grasps
out of the target, the candidates tested and the seconds, per category how many objects
have at least ``--qualify`` (8) of them, and the approach tilts of the validated grasps.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).parent / "results"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--set", default="72", choices=("1", "19", "72"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--shelf", action="store_true", help="survey the shelf grasp sets")
    parser.add_argument("--qualify", type=int, default=8, help="shelf grasps an object needs")
    args = parser.parse_args()
    if args.shelf:
        _shelf_survey(args)
        return
    with tempfile.TemporaryDirectory(prefix="optimus-objects-") as cache:
        os.environ["OPTIMUS_CACHE_DIR"] = cache
        # Imported after the cache is redirected; worker processes inherit the variable.
        from optimus_envs.objects.catalog import build_catalog
        from optimus_envs.objects.cli import build_library, summary_table
        from optimus_envs.objects.library import load_grasps, object_set

        started = time.perf_counter()
        catalog_seconds = 0.0
        build_catalog()
        catalog_seconds = time.perf_counter() - started
        names = object_set(args.set)
        started = time.perf_counter()
        cold = build_library(names, args.workers)
        cold_seconds = time.perf_counter() - started
        started = time.perf_counter()
        cached = build_library(names, 1)
        cached_seconds = time.perf_counter() - started
        assert all(r.cached for r in cached), "the second build did not come from the cache"
        approach_down = np.concatenate(
            [-load_grasps(n).successful().transforms[:, 2, 2] for n in names]
        )
    validated = [r.validated for r in cold]
    report = {
        "set": args.set,
        "workers": args.workers,
        "objects": len(cold),
        "catalog_seconds": catalog_seconds,
        "cold_build_seconds": cold_seconds,
        "cached_build_seconds": cached_seconds,
        "validated_grasps": {
            "min": min(validated),
            "median": statistics.median(validated),
            "max": max(validated),
            "objects_below_50": [r.name for r in cold if r.validated < 50],
        },
        "held_fraction": sum(validated) / sum(r.candidates for r in cold),
        "top_down_fraction": float(np.mean(approach_down > np.cos(np.deg2rad(30)))),
        "per_object": [r.__dict__ for r in cold],
    }
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "object_library.json").write_text(json.dumps(report, indent=2))
    table = summary_table(cold)
    lines = [
        f"# Object library (set {args.set}, {len(cold)} objects, {args.workers} workers)",
        "",
        f"- Catalog (procedural meshes): {catalog_seconds:.1f} s",
        f"- Cold build (CoACD + grasp sampling and validation): {cold_seconds:.0f} s",
        f"- Cached build (load everything): {cached_seconds:.1f} s "
        f"({cold_seconds / cached_seconds:.0f}x faster)",
        f"- Validated grasps per object: min {min(validated)}, median "
        f"{statistics.median(validated):g}, max {max(validated)}; objects below 50: "
        f"{report['validated_grasps']['objects_below_50'] or 'none'}",
        f"- Candidates that held: {report['held_fraction']:.0%}; validated grasps within 30 "
        f"degrees of top-down: {report['top_down_fraction']:.0%}",
        "",
        table,
        "",
    ]
    (RESULTS / "object_library.md").write_text("\n".join(lines))
    print("\n".join(lines))
    _plot(validated, approach_down, RESULTS / "object_library.png")


def _shelf_survey(args: argparse.Namespace) -> None:
    from optimus_envs.objects.build import SHELF_GRASP_SETTINGS
    from optimus_envs.objects.catalog import CATEGORIES
    from optimus_envs.objects.cli import build_library
    from optimus_envs.objects.decomposition import decompose
    from optimus_envs.objects.library import library_assets, load_shelf_grasps, object_set

    names = object_set(args.set)
    started = time.perf_counter()
    for name in names:  # decompositions first, so the shelf timings are grasps only
        decompose(library_assets()[name].mesh)
    decomposition_seconds = time.perf_counter() - started
    started = time.perf_counter()
    reports = build_library(names, args.workers, shelf=True)
    build_seconds = time.perf_counter() - started
    target = SHELF_GRASP_SETTINGS.target_successes
    rows, tilts, closing_tilts = [], [], []
    for report in reports:
        held = load_shelf_grasps(report.name).successful()
        approaches = held.approaches
        tilts.extend(np.degrees(np.arcsin(np.clip(-approaches[:, 2], -1, 1))).tolist())
        closing_tilts.extend(
            np.degrees(np.arcsin(np.clip(np.abs(held.transforms[:, 2, 1]), 0, 1))).tolist()
        )
        heights = held.transforms[:, 2, 3]
        rows.append(
            {
                "name": report.name,
                "category": report.category,
                "validated": report.validated,
                "target": target,
                "candidates": report.candidates,
                "seconds": round(report.grasp_seconds, 2),
                "cached": report.cached,
                "tcp_height_range": [float(heights.min()), float(heights.max())]
                if len(held)
                else None,
            }
        )
    qualifying = [r["name"] for r in rows if r["validated"] >= args.qualify]
    cold = [r for r in rows if not r["cached"]]
    by_category = {c: [r for r in rows if r["category"] == c] for c in CATEGORIES}
    report = {
        "set": args.set,
        "workers": args.workers,
        "target": target,
        "qualify_at": args.qualify,
        "settings_key": SHELF_GRASP_SETTINGS.key(),
        "objects": len(rows),
        "qualifying": len(qualifying),
        "qualifying_objects": qualifying,
        "objects_without_shelf_grasps": [r["name"] for r in rows if r["validated"] == 0],
        "decomposition_seconds": decomposition_seconds,
        "shelf_build_seconds": build_seconds,
        "cold_objects": len(cold),
        "cold_seconds_per_object": {
            "min": min((r["seconds"] for r in cold), default=None),
            "median": statistics.median([r["seconds"] for r in cold]) if cold else None,
            "max": max((r["seconds"] for r in cold), default=None),
        },
        "held_fraction": sum(r["validated"] for r in rows)
        / max(1, sum(r["candidates"] for r in rows)),
        "approach_tilt_deg": _spread(tilts),
        "closing_tilt_deg": _spread(closing_tilts),
        "per_category": {
            c: {
                "objects": len(group),
                "qualifying": sum(r["validated"] >= args.qualify for r in group),
                "validated": [r["validated"] for r in group],
            }
            for c, group in by_category.items()
            if group
        },
        "per_object": rows,
    }
    clearance = SHELF_GRASP_SETTINGS.validation.shelf.clearance
    without = report["objects_without_shelf_grasps"]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "object_library_shelf.json").write_text(json.dumps(report, indent=2))
    lines = [
        f"# Shelf grasps (set {args.set}, {len(rows)} objects, {args.workers} workers)",
        "",
        f"Horizontal approaches validated under a board {clearance:.2f} m above the support"
        f" (settings key {report['settings_key']}); target {target} per object.",
        "",
        f"- Objects with at least {args.qualify} shelf grasps: "
        f"**{len(qualifying)} of {len(rows)}**; with none: {without or 'none'}",
        f"- Candidates that held: {report['held_fraction']:.0%}",
        f"- Decompositions (reused or built first): {decomposition_seconds:.0f} s; shelf sets: "
        f"{build_seconds:.0f} s for {len(cold)} cold builds"
        + (
            f", {report['cold_seconds_per_object']['min']:.0f} / "
            f"{report['cold_seconds_per_object']['median']:.0f} / "
            f"{report['cold_seconds_per_object']['max']:.0f} s per object (min / median / max)"
            if cold
            else ""
        ),
        f"- Approach tilt below horizontal of the validated grasps (deg): "
        f"{_describe(report['approach_tilt_deg'])}; closing-axis tilt: "
        f"{_describe(report['closing_tilt_deg'])}",
        "",
        f"| category | objects | with >= {args.qualify} | validated per object |",
        "|---|---|---|---|",
    ]
    for category, entry in report["per_category"].items():
        lines.append(
            f"| {category} | {entry['objects']} | {entry['qualifying']} | "
            f"{' '.join(str(v) for v in entry['validated'])} |"
        )
    lines += [
        "",
        "| object | validated / target | candidates | seconds | cached |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['name']} | {r['validated']} / {target} | {r['candidates']} | "
            f"{r['seconds']:.1f} | {'yes' if r['cached'] else 'no'} |"
        )
    lines.append("")
    (RESULTS / "object_library_shelf.md").write_text("\n".join(lines))
    print("\n".join(lines))


def _spread(values: list[float]) -> dict[str, float] | None:
    if not values:
        return None
    return {
        "min": float(np.min(values)),
        "median": float(np.median(values)),
        "max": float(np.max(values)),
    }


def _describe(spread: dict[str, float] | None) -> str:
    if spread is None:
        return "none"
    return (
        f"{spread['min']:.1f} / {spread['median']:.1f} / {spread['max']:.1f} (min / median / max)"
    )


def _plot(validated: list[int], approach_down: np.ndarray, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 3.5))
    left.hist(validated, bins=20, color="#4c72b0")
    left.axvline(50, color="k", linestyle="--", linewidth=1)
    left.set_xlabel("validated grasps per object")
    left.set_ylabel("objects")
    angles = np.degrees(np.arccos(np.clip(approach_down, -1, 1)))
    right.hist(angles, bins=36, range=(0, 180), color="#55a868")
    right.set_xlabel("approach angle from straight down (deg)")
    right.set_ylabel("validated grasps")
    figure.tight_layout()
    figure.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
