"""Where a benchmark that runs on the CPU or a GPU writes its JSON and markdown.

The CPU results are the committed reference and keep the plain name
(``policy_latency.json``); a run on another device gets the device as a suffix
(``policy_latency_cuda.json``), so a GPU run never overwrites the CPU table.
"""

from __future__ import annotations

import json
from pathlib import Path


def write_device_results(out: Path, stem: str, device: str, report: dict, markdown: str) -> None:
    """Write ``report`` as JSON and ``markdown`` beside it, named for ``stem`` and ``device``."""
    suffix = "" if device == "cpu" else f"_{device}"
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{stem}{suffix}.json").write_text(json.dumps(report, indent=2))
    (out / f"{stem}{suffix}.md").write_text(markdown)
