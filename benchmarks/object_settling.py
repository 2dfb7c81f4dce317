"""The drop check on every library object: does each come to rest on a table where it landed?

    uv run python benchmarks/object_settling.py [--set 72]

Each object is dropped 2 mm above the table and simulated for a second
(``optimus_envs.scene.settling``); it passes when it neither explodes, sinks, slides,
topples, jitters nor penetrates the table past ``SettleLimits``. The test suite runs the
same check on the 19-object set; this covers the rest, whose first-run convex
decompositions (minutes of CoACD, then cached) would slow a fresh suite. It exits
non-zero if any object fails. Writes ``benchmarks/results/object_settling.{json,md}``.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

RESULTS = Path(__file__).parent / "results"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--set", default="72", choices=("1", "19", "72"))
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    from optimus_envs.objects.library import object_set
    from optimus_envs.scene.settling import SettleLimits, settle_on_table

    started = time.perf_counter()
    results = [settle_on_table(name) for name in tqdm(object_set(args.set), desc="settle")]
    seconds = time.perf_counter() - started
    failed = {r.name: r.problems() for r in results if r.problems()}
    report = {
        "set": args.set,
        "objects": len(results),
        "failed": failed,
        "limits": asdict(SettleLimits()),
        "seconds": seconds,
        "per_object": [asdict(r) for r in results],
    }
    args.out.mkdir(exist_ok=True)
    (args.out / "object_settling.json").write_text(json.dumps(report, indent=2))
    worst = max(results, key=lambda r: r.tilt_degrees)
    lines = [
        f"# Drop check, object set {args.set}",
        "",
        f"- {len(results) - len(failed)} of {len(results)} objects come to rest where they "
        f"landed ({seconds:.0f} s, decompositions from the cache or built on the way)",
        f"- Failed: {'; '.join(p for ps in failed.values() for p in ps) or 'none'}",
        f"- Largest tilt: {worst.name}, {worst.tilt_degrees:.2f} deg",
        "",
        "| object | speed (mm/s) | jitter (mm) | slide (mm) | tilt (deg) | penetration (mm) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    lines += [
        f"| {r.name} | {1e3 * r.speed:.2f} | {1e3 * r.jitter:.3f} | {1e3 * r.slide:.1f} | "
        f"{r.tilt_degrees:.2f} | {1e3 * r.penetration:.2f} |"
        for r in results
    ]
    (args.out / "object_settling.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:6]))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
