"""``optimus-objects``: build the object library ahead of time and report on it.

``optimus-objects build [--set 72] [--workers 2]`` decomposes every object of the set with
CoACD and finds and validates its grasps, in parallel, with a progress bar; objects already
in the cache are loaded, not rebuilt. It ends with a per-category table of convex parts
and validated grasps and writes the same as JSON and markdown next to the cache. With
``--shelf`` it builds the shelf grasp sets instead (horizontal approaches validated under a
board; an object with none is reported, not an error, unless ``--min-grasps`` asks).
``optimus-objects list`` prints the sets and where the objects come from.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

from optimus_envs.objects.build import (
    SHELF_GRASP_SETTINGS,
    ObjectBuildReport,
    build_object,
    library_dir,
)
from optimus_envs.objects.library import library_source, object_set


def _build_one(name: str, shelf: bool = False) -> ObjectBuildReport:
    source = library_source()
    if shelf:  # sampled on the mesh: dataset grasps were not made for a shelf
        return build_object(source.assets[name], grasp_settings=SHELF_GRASP_SETTINGS)
    return build_object(source.assets[name], source_grasps=source.dataset_grasps.get(name))


def build_library(
    names: tuple[str, ...], workers: int, shelf: bool = False
) -> list[ObjectBuildReport]:
    """Build (or load) every named object (its shelf grasps with ``shelf``); one process
    per worker."""
    reports: list[ObjectBuildReport] = []
    progress = tqdm(total=len(names), desc="objects", unit="obj")
    if workers <= 1:
        for name in names:
            reports.append(_build_one(name, shelf))
            progress.update()
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(_build_one, name, shelf) for name in names]
            for future in as_completed(futures):
                reports.append(future.result())
                progress.update()
    progress.close()
    return sorted(reports, key=lambda r: r.name)


def summary_table(reports: list[ObjectBuildReport]) -> str:
    """Per category: objects, convex parts and validated grasps (min / median / max)."""
    by_category: dict[str, list[ObjectBuildReport]] = defaultdict(list)
    for report in reports:
        by_category[report.category].append(report)
    lines = [
        "| category | objects | convex parts (median) | validated grasps min / median / max "
        "| held / tested |",
        "|---|---|---|---|---|",
    ]
    for category in sorted(by_category):
        group = by_category[category]
        grasps = [r.validated for r in group]
        held = sum(r.validated for r in group) / max(1, sum(r.candidates for r in group))
        lines.append(
            f"| {category} | {len(group)} | {statistics.median(r.parts for r in group):g} | "
            f"{min(grasps)} / {statistics.median(grasps):g} / {max(grasps)} | {held:.0%} |"
        )
    grasps = [r.validated for r in reports]
    lines.append(
        f"| **all** | {len(reports)} | {statistics.median(r.parts for r in reports):g} | "
        f"{min(grasps)} / {statistics.median(grasps):g} / {max(grasps)} | "
        f"{sum(grasps) / max(1, sum(r.candidates for r in reports)):.0%} |"
    )
    return "\n".join(lines)


def _build(args: argparse.Namespace) -> int:
    names = object_set(args.set)
    started = time.perf_counter()
    reports = build_library(names, args.workers, args.shelf)
    seconds = time.perf_counter() - started
    table = summary_table(reports)
    cached = sum(r.cached for r in reports)
    kind = "shelf grasps" if args.shelf else "objects"
    print(f"\nLibrary: {library_source().description}, set {args.set}: {len(reports)} {kind}")
    print(f"{cached} loaded from the cache, {len(reports) - cached} built, in {seconds:.1f} s\n")
    print(table)
    out = Path(args.out) if args.out else library_dir()
    out.mkdir(parents=True, exist_ok=True)
    payload = {
        "set": args.set,
        "shelf": args.shelf,
        "source": library_source().description,
        "workers": args.workers,
        "seconds": seconds,
        "objects": [asdict(r) for r in reports],
    }
    stem = f"build_report_{'shelf_' if args.shelf else ''}{args.set}"
    (out / f"{stem}.json").write_text(json.dumps(payload, indent=2))
    (out / f"{stem}.md").write_text(table + "\n")
    min_grasps = args.min_grasps if args.min_grasps is not None else (0 if args.shelf else 50)
    too_few = [r.name for r in reports if r.validated < min_grasps]
    if too_few:
        print(f"\nObjects with fewer than {min_grasps} validated grasps: {too_few}")
        return 1
    return 0


def _list(_args: argparse.Namespace) -> int:
    print(f"Source: {library_source().description}")
    for key in ("1", "19", "72"):
        names = object_set(key)
        print(f"set {key} ({len(names)}): {', '.join(names)}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="optimus-objects", description=__doc__.split("\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    build = commands.add_parser("build", help="decompose and grasp a set of objects")
    build.add_argument("--set", default="72", choices=("1", "19", "72"))
    build.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    build.add_argument("--out", default=None, help="where to write the report (default: cache)")
    build.add_argument(
        "--min-grasps",
        type=int,
        default=None,
        help="fail if an object has fewer validated grasps (default: 50; 0 with --shelf)",
    )
    build.add_argument("--shelf", action="store_true", help="build the shelf grasp sets")
    build.set_defaults(run=_build)
    listing = commands.add_parser("list", help="print the named sets")
    listing.set_defaults(run=_list)
    args = parser.parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    raise SystemExit(main())
