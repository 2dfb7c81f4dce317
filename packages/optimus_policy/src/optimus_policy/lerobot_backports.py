"""A LeRobot fix that lerobot 0.6.x lacks: windowed (delta) queries through column views.

Why: a policy with a context window asks LeRobot's dataset for 8 frames of each windowed
key per sample. In lerobot 0.6.1 ``DatasetReader._query_hf_dataset`` reads them as
``hf_dataset[key][indices]``. Because LeRobot sets a custom transform on the HF dataset,
``datasets`` (4.4 and later, 4.8.5 here) turns that into a read of *whole rows*, and
building the lazy ``Column`` deep-copies the dataset's ``Features`` three times per key.
That makes a lowdim training sample several times dearer than reading per-key
``select_columns`` views (``benchmarks/train_throughput.py`` times both): enough that a
loader worker needs about a whole core to keep up with the lowdim update on a 2-core CPU,
where with the views it needs a fraction of one.

Upstream analysed this in huggingface/lerobot#2895 and fixed it in #4314 (cached per-key
``select_columns`` views), merged after 0.6.1 was released. This module is our own
implementation of the same idea, for the lerobot 0.6 that this project pins; drop it
when the pin moves to a lerobot that has the fix. It returns exactly what the stock
method returns (``tests/policy/test_lerobot_backports.py`` compares every key).

It is opt-in, applied by the training entry point (:mod:`optimus_policy.lerobot_train`,
which ``optimus-train`` runs) rather than on import, so importing ``optimus_policy``
never changes LeRobot's behaviour. ``lerobot-train`` starts its DataLoader workers with
``spawn``: fresh interpreters that unpickle the dataset. So the backport also pickles
``DatasetReader`` through this module, and a worker that unpickles one applies it too.
"""

from __future__ import annotations

import copyreg
import importlib.metadata
from dataclasses import dataclass, field

import datasets
import torch
from lerobot.datasets.dataset_reader import DatasetReader

from optimus_policy.errors import LeRobotVersionError

BACKPORTED_TO = "0.6."  # the lerobot minor series whose reader this replaces


@dataclass
class ColumnViews:
    """One ``select_columns`` view per key of one HF dataset, built on first use.

    ``select_columns`` is a schema projection (no data is copied) that keeps LeRobot's
    column-wise torch transform, so a row query on a view reads and converts one column.
    """

    source: datasets.Dataset
    by_key: dict[str, datasets.Dataset] = field(default_factory=dict)

    def rows(self, key: str, indices: list[int]) -> torch.Tensor:
        if key not in self.by_key:
            self.by_key[key] = self.source.select_columns(key)
        return torch.stack(self.by_key[key][indices][key])


def query_by_column_views(reader: DatasetReader, query_indices: dict[str, list[int]]) -> dict:
    """What ``DatasetReader._query_hf_dataset`` returns, read through per-key views.

    ``query_indices`` maps each windowed key to absolute frame indices, as LeRobot's
    ``_get_query_indices`` gives them; video keys are skipped, as upstream does (their
    frames come from the decoder).
    """
    views = reader.__dict__.get("_column_views")
    if views is None or views.source is not reader.hf_dataset:  # (re)loaded dataset
        views = ColumnViews(reader.hf_dataset)
        reader._column_views = views
    to_relative = reader._absolute_to_relative_idx
    result = {}
    for key, absolute in query_indices.items():
        if key in reader._meta.video_keys:
            continue
        relative = absolute if to_relative is None else [to_relative[i] for i in absolute]
        result[key] = views.rows(key, relative)
    return result


def use_column_view_delta_queries() -> None:
    """Make LeRobot's dataset reader answer windowed queries through column views.

    Idempotent. It patches ``DatasetReader`` for this process and for the loader workers
    that unpickle its readers, so call it from an entry point, as
    :mod:`optimus_policy.lerobot_train` does.
    """
    if DatasetReader._query_hf_dataset is _query_hf_dataset:
        return
    version = importlib.metadata.version("lerobot")
    if not version.startswith(BACKPORTED_TO):
        raise LeRobotVersionError(
            f"optimus_policy.lerobot_backports replaces lerobot {BACKPORTED_TO}x's dataset "
            f"reader, but lerobot {version} is installed. Newer lerobot releases have the "
            "fix themselves (huggingface/lerobot#4314): remove the backport call."
        )
    DatasetReader._query_hf_dataset = _query_hf_dataset
    copyreg.pickle(DatasetReader, _pickle_reader)


def _pickle_reader(reader: DatasetReader) -> tuple:
    # (constructor, args, state), as default pickling does, so reference cycles through
    # the reader still unpickle; the views are rebuilt on first use, not shipped.
    state = {key: value for key, value in vars(reader).items() if key != "_column_views"}
    return _unpickled_reader, (), state


def _unpickled_reader() -> DatasetReader:
    use_column_view_delta_queries()
    return DatasetReader.__new__(DatasetReader)


def _query_hf_dataset(self: DatasetReader, query_indices: dict[str, list[int]]) -> dict:
    return query_by_column_views(self, query_indices)
