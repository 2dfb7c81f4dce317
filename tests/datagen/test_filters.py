"""The paper's demonstration filters and the data generator's stopping rule."""

import numpy as np
import pytest

from optimus_tamp.datagen.config import DatagenConfig
from optimus_tamp.datagen.filters import PathLengthFilter, WorkspaceBox, tcp_path_length
from optimus_tamp.datagen.generate import _stopping_shard


def test_path_length_of_a_synthetic_trajectory():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0]], float)
    assert tcp_path_length(square) == pytest.approx(4.0)
    assert tcp_path_length(square[:1]) == 0.0


def test_workspace_box_rejects_any_excursion():
    box = WorkspaceBox(low=(0, 0, 0), high=(1, 1, 1))
    inside = np.random.default_rng(0).uniform(0.1, 0.9, (50, 3))
    assert box.contains(inside)
    outside = inside.copy()
    outside[30, 2] = 1.01  # one step above the box is enough
    assert not box.contains(outside)


def test_path_length_filter_drops_outliers_beyond_two_sigma():
    lengths = [1.0] * 40 + [1.1] * 40 + [5.0]
    length_filter = PathLengthFilter.fit(lengths)
    assert length_filter.threshold == pytest.approx(np.mean(lengths) + 2 * np.std(lengths))
    kept = [x for x in lengths if length_filter.keeps(x)]
    assert len(kept) == 80 and 5.0 not in kept
    with pytest.raises(ValueError):
        PathLengthFilter.fit([])


def _summary(seed, success=True, inside=True, length=1.0):
    return {
        "seed": seed,
        "success": success,
        "failure": None if success else "x",
        "in_workspace": inside,
        "path_length": length,
    }


def test_stopping_rule_uses_the_first_shards_that_suffice(tmp_path):
    config = DatagenConfig(env_id="Optimus/Stack-v0", num_demos=10, out=tmp_path / "d")
    shards = {
        0: [_summary(s, length=1.0 + 0.1 * (s % 2)) for s in range(6)]
        + [_summary(6, success=False), _summary(7, inside=False)],
        1: [_summary(s, length=1.05) for s in range(8, 12)] + [_summary(12, length=9.0)],
        2: [_summary(s) for s in range(13, 18)],
    }
    stop, kept = _stopping_shard(shards, config)
    assert stop == 1
    assert [s["seed"] for s in kept] == [0, 1, 2, 3, 4, 5, 8, 9, 10, 11]  # no 6, 7 or 12
    # A missing earlier shard blocks the decision however many later shards are done.
    del shards[0]
    assert _stopping_shard(shards, config)[0] is None
