"""Store episode records on disk without pickle: arrays in ``.npz``, the rest in JSON."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from optimus_tamp.datagen.episode import EpisodeRecord

_ARRAYS = ("initial_sim_state", "final_sim_state", "actions", "tcp_positions")
_SCALARS = (
    "seed",
    "success",
    "failure",
    "failure_reason",
    "plan_time_s",
    "plan_cost",
    "replans",
    "wall_time_s",
)


def save_records(records: list[EpisodeRecord], directory: Path) -> None:
    arrays = {f"{i}/{name}": getattr(r, name) for i, r in enumerate(records) for name in _ARRAYS}
    arrays |= {
        f"{i}/executed_actions": r.executed_actions
        for i, r in enumerate(records)
        if r.executed_actions is not None
    }
    np.savez(directory / "records.npz", **arrays)
    meta = [
        {name: getattr(r, name) for name in _SCALARS}
        | {"skeleton": list(r.skeleton), "extras": r.extras}
        for r in records
    ]
    (directory / "records.json").write_text(json.dumps(meta, indent=1))


def load_records(directory: Path) -> list[EpisodeRecord]:
    meta = json.loads((directory / "records.json").read_text())
    with np.load(directory / "records.npz", allow_pickle=False) as arrays:
        return [
            EpisodeRecord(
                **{k: m[k] for k in _SCALARS},
                skeleton=tuple(m["skeleton"]),
                extras=m["extras"],
                **{name: arrays[f"{i}/{name}"] for name in _ARRAYS},
                executed_actions=arrays.get(f"{i}/executed_actions"),
            )
            for i, m in enumerate(meta)
        ]
