"""Action bins for BeT: k-means (SciPy's ``kmeans2``, k-means++) on a dataset's actions.

Actions are read straight from the LeRobot dataset's parquet files (no video decoding).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
from scipy.cluster.vq import kmeans2

from optimus_policy.errors import DatasetError, DatasetNotFoundError


def dataset_actions(root: Path, key: str = "action") -> np.ndarray:
    files = sorted((Path(root) / "data").rglob("*.parquet"))
    if not files:
        raise DatasetNotFoundError(
            f"No data parquet files under {root}/data: not a LeRobot v3 dataset. Pass the root "
            "that optimus-datagen wrote."
        )
    columns = [
        np.stack(pq.read_table(f, columns=[key]).column(key).to_numpy(zero_copy_only=False))
        for f in files
    ]
    return np.concatenate(columns).astype(np.float64)


def fit_bins(actions: np.ndarray, bins: int, seed: int, max_samples: int) -> np.ndarray:
    """``bins`` cluster centres ``(bins, A)`` of ``actions`` ``(N, A)``, reproducibly."""
    if len(actions) < bins:
        raise DatasetError(
            f"BeT needs at least {bins} actions to cluster, the dataset has {len(actions)}; "
            "lower --policy.num_bins or generate more demos."
        )
    rng = np.random.default_rng(seed)
    if len(actions) > max_samples:
        actions = actions[rng.choice(len(actions), max_samples, replace=False)]
    centres, _ = kmeans2(actions, bins, minit="++", seed=rng, iter=50)
    return centres.astype(np.float32)
