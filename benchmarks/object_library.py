"""Object library build time (cold and cached) and the validated-grasp distribution.

    uv run python benchmarks/object_library.py --workers 2

The cold build runs ``optimus-objects build``'s code on an empty cache (a temporary
``OPTIMUS_CACHE_DIR``): CoACD for every non-convex object, antipodal sampling and MuJoCo
validation of grasps until 64 hold per object. The cached build then loads everything
from that cache. Writes ``benchmarks/results/object_library.{json,md,png}``: timings, per
category convex parts and validated grasps, and a histogram of validated grasps per object
and of grasp approach directions.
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
    args = parser.parse_args()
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
