"""Train/validation episodes of an Optimus dataset (the ``gen/split`` episode column).

``optimus-datagen`` stores a 90/10 split per episode. Training uses the train episodes
(passed to LeRobot as ``--dataset.episodes``) and evaluation resets the simulator to the
validation episodes' initial states, so policies are scored on held-out problems.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq

from optimus_policy.errors import DatasetNotFoundError

SPLIT_COLUMN = "gen/split"


def episode_splits(root: Path) -> dict[str, list[int]]:
    """Episode indices by split; every episode is ``train`` if the column is absent."""
    files = sorted((Path(root) / "meta" / "episodes").rglob("*.parquet"))
    if not files:
        raise DatasetNotFoundError(
            f"{root} has no meta/episodes/*.parquet: not a LeRobot v3 dataset. Pass the "
            "root that optimus-datagen wrote."
        )
    splits: dict[str, list[int]] = {"train": [], "validation": []}
    for path in files:
        table = pq.read_table(path)
        indices = table.column("episode_index").to_pylist()
        names = (
            table.column(SPLIT_COLUMN).to_pylist()
            if SPLIT_COLUMN in table.column_names
            else ["train"] * len(indices)
        )
        for index, name in zip(indices, names, strict=True):
            splits.setdefault(name, []).append(int(index))
    return {name: sorted(values) for name, values in splits.items()}
