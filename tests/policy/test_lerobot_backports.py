"""The column-view backport of LeRobot's windowed queries returns what LeRobot returns."""

import copyreg
import importlib.metadata
import multiprocessing

import pytest
import torch
from lerobot.datasets.dataset_reader import DatasetReader
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from optimus_policy import lerobot_backports
from optimus_policy.lerobot_backports import query_by_column_views, use_column_view_delta_queries

from .synthetic import write_dataset

WINDOW = [i / 20 for i in range(-7, 1)]  # the Transformer-GMM's 8 frames at 20 fps


@pytest.fixture(scope="module")
def windowed_dataset(tmp_path_factory):
    """Episodes 1 and 3 of four, so relative and absolute frame indices differ."""
    root = write_dataset(tmp_path_factory.mktemp("backport") / "data", episodes=4, length=12)
    deltas = {"observation.state": WINDOW, "observation.environment_state": WINDOW}
    deltas["action"] = [0.0, 0.05]
    return LeRobotDataset("test/synthetic", root=root, episodes=[1, 3], delta_timestamps=deltas)


@pytest.fixture
def stock_lerobot(monkeypatch):
    """LeRobot's reader and pickling as they were, restored after a test installs ours."""
    monkeypatch.setattr(DatasetReader, "_query_hf_dataset", DatasetReader._query_hf_dataset)
    yield
    copyreg.dispatch_table.pop(DatasetReader, None)


def test_the_views_read_what_the_stock_reader_reads(windowed_dataset):
    reader = windowed_dataset.reader
    keys = ("observation.state", "observation.environment_state", "action")
    for relative in range(len(windowed_dataset)):  # episode starts pad with the first frame
        absolute = int(reader.hf_dataset[relative]["index"])
        episode = int(reader.hf_dataset[relative]["episode_index"])
        query, _ = reader._get_query_indices(absolute, episode)
        stock = reader._query_hf_dataset(query)
        ours = query_by_column_views(reader, query)
        assert set(ours) == set(stock) == set(keys)
        for key in keys:
            assert ours[key].dtype == stock[key].dtype
            assert torch.equal(ours[key], stock[key]), (relative, key)


def test_installed_backport_gives_identical_samples(windowed_dataset, stock_lerobot):
    stock = [windowed_dataset[i] for i in range(len(windowed_dataset))]
    use_column_view_delta_queries()
    use_column_view_delta_queries()  # idempotent
    assert DatasetReader._query_hf_dataset is lerobot_backports._query_hf_dataset
    after_backport = [windowed_dataset[i] for i in range(len(stock))]
    for before, after in zip(stock, after_backport, strict=True):
        assert before.keys() == after.keys()
        for key, value in before.items():
            if isinstance(value, torch.Tensor):
                assert torch.equal(value, after[key]), key
            else:
                assert value == after[key], key


def test_the_backport_refuses_a_lerobot_it_was_not_written_for(stock_lerobot, monkeypatch):
    monkeypatch.setattr(importlib.metadata, "version", lambda name: "0.7.1")
    with pytest.raises(RuntimeError, match="lerobot#4314"):
        use_column_view_delta_queries()


def _reader_method_after_unpickling(dataset: LeRobotDataset) -> str:
    """Run in a spawned interpreter: whose ``_query_hf_dataset`` the reader got there."""
    assert dataset[len(dataset) - 1]["observation.state"].shape == (len(WINDOW), 9)
    return DatasetReader._query_hf_dataset.__module__


def test_spawned_loader_workers_apply_the_backport(windowed_dataset, stock_lerobot):
    """lerobot-train's workers are spawned: they unpickle the dataset in a fresh process."""
    context = multiprocessing.get_context("spawn")
    with context.Pool(1) as pool:
        stock = pool.apply(_reader_method_after_unpickling, (windowed_dataset,))
    use_column_view_delta_queries()
    with context.Pool(1) as pool:
        ours = pool.apply(_reader_method_after_unpickling, (windowed_dataset,))
    assert (stock, ours) == ("lerobot.datasets.dataset_reader", "optimus_policy.lerobot_backports")
