"""The evaluation problems: the initial simulator states of a dataset's validation episodes.

The paper evaluates on held-out TAMP problems. Every Optimus dataset stores the exact
float64 simulator state per frame (``sim_state``) and a per-episode split, so the env can
be reset bitwise to the start of each validation episode.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow.compute as pc
import pyarrow.parquet as pq

from optimus_policy.errors import ConfigError, DatasetError, DatasetNotFoundError
from optimus_policy.splits import episode_splits

SIM_STATE_KEY = "sim_state"


@dataclass(frozen=True)
class Problem:
    episode_index: int
    seed: int | None
    sim_state: np.ndarray


def _episode_table(root: Path):
    if not Path(root).is_dir():
        raise DatasetNotFoundError(
            f"No dataset at {root}; pass the directory optimus-datagen --out wrote."
        )
    files = sorted((Path(root) / "meta" / "episodes").rglob("*.parquet"))
    if not files:
        raise DatasetError(
            f"{root} is not a LeRobot v3 dataset (no meta/episodes/*.parquet); pass the "
            "directory optimus-datagen --out wrote, or regenerate it if it was cut short."
        )
    return pq.read_table(files)


def dataset_env_kwargs(root: Path) -> tuple[str, dict]:
    """The env id and kwargs the dataset was generated with (``gen/env_*`` columns)."""
    table = _episode_table(root)
    if "gen/env_id" not in table.column_names:
        raise DatasetError(f"{root} was not made by optimus-datagen (no gen/env_id column).")
    env_id = table.column("gen/env_id")[0].as_py()
    kwargs = json.loads(table.column("gen/env_kwargs")[0].as_py())
    return env_id, kwargs


def validation_problems(
    root: Path, count: int, split: str = "validation", skip: int = 0
) -> list[Problem]:
    """``count`` episodes of ``split`` after its first ``skip``, with their initial states.

    ``skip`` keeps two uses of one split apart: ``optimus-eval`` scores the first 50
    validation episodes, and ``optimus-select`` picks a checkpoint on the ones after them.
    """
    root = Path(root)
    if count < 1 or skip < 0:
        raise ConfigError(
            f"Need at least one problem and skip >= 0, got {count} and {skip}; pass "
            "--episodes 1 or more and --skip 0 or more."
        )
    episodes = episode_splits(root).get(split, [])
    if not episodes:
        raise DatasetError(f"{root} has no {split!r} episodes to evaluate on.")
    if skip + count > len(episodes):
        wanted = f"{count} requested" + (f" after the first {skip}" if skip else "")
        raise DatasetError(
            f"{root} has {len(episodes)} {split} episodes, fewer than the {wanted}; "
            "generate more demos or pass a smaller --episodes" + (" or --skip." if skip else ".")
        )
    chosen = episodes[skip : skip + count]
    meta = _episode_table(root)
    seeds = {}
    if "gen/seed" in meta.column_names:
        seeds = dict(
            zip(
                meta.column("episode_index").to_pylist(),
                meta.column("gen/seed").to_pylist(),
                strict=True,
            )
        )
    data = pq.read_table(
        sorted((root / "data").rglob("*.parquet")),
        columns=["episode_index", "frame_index", SIM_STATE_KEY],
        filters=[("frame_index", "==", 0)],
    )
    if SIM_STATE_KEY not in data.column_names:
        raise DatasetError(f"{root} stores no {SIM_STATE_KEY!r}: the simulator cannot be restored.")
    problems = []
    for episode in chosen:
        rows = data.filter(pc.equal(data.column("episode_index"), episode))
        if rows.num_rows != 1:
            raise DatasetError(f"Episode {episode} of {root} has no first frame.")
        state = np.array(rows.column(SIM_STATE_KEY)[0].as_py(), dtype=np.float64)
        problems.append(Problem(episode, seeds.get(episode), state))
    return problems
