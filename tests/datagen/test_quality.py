"""The demo-quality report, measured from a real noisy dataset and checked against what
generation counted."""

import json
import shutil
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest

from optimus_tamp.datagen.config import DatagenConfig
from optimus_tamp.datagen.generate import SUMMARY_NAME, generate
from optimus_tamp.datagen.quality import measure_demo_quality


@pytest.fixture(scope="module")
def noisy_dataset(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("quality") / "stack"
    config = DatagenConfig(
        "Optimus/Stack-v0",
        num_demos=3,
        out=out,
        seed=21,
        camera_names=(),
        action_noise=0.1,
        action_noise_rotation=0.02,
    )
    generate(config)
    return out


def test_it_agrees_with_generation_and_measures_the_noise(noisy_dataset: Path):
    quality = measure_demo_quality(noisy_dataset)
    summary = json.loads((noisy_dataset / SUMMARY_NAME).read_text())
    assert (quality.env_id, quality.episodes) == ("Optimus/Stack-v0", 3)
    assert quality.validation_episodes == summary["validation_episodes"]
    assert quality.replanned == summary["kept_replanned"]
    assert quality.gripper_changes_mean == pytest.approx(summary["kept_gripper_changes_mean"])
    assert sum(quality.gripper_changes.values()) == 3
    assert quality.fewest_gripper_changes >= 2  # one grasp, one release at the least
    assert quality.settings["action_noise"] == 0.1
    assert quality.settings["action_noise_rotation"] == 0.02
    # About 300 frames x 3 dims: the measured spread is within a few percent of the std.
    assert quality.executed_deviation_translation == pytest.approx(0.1, rel=0.12)
    assert quality.executed_deviation_rotation == pytest.approx(0.02, rel=0.12)
    assert quality.executed_deviation_arm == pytest.approx(
        (0.1**2 / 2 + 0.02**2 / 2) ** 0.5, rel=0.12
    )
    assert quality.length_mean == pytest.approx(summary["demo_length_mean"], rel=0.3)


def test_joint_actions_get_one_spread_over_the_joints(tmp_path: Path):
    out = tmp_path / "joints"
    config = DatagenConfig(
        "Optimus/Stack-v0",
        num_demos=1,
        out=out,
        seed=21,
        camera_names=(),
        control_mode="joint_delta_position",
        action_noise=0.05,
    )
    generate(config)
    quality = measure_demo_quality(out)
    assert quality.executed_deviation_arm == pytest.approx(0.05, rel=0.15)
    assert quality.executed_deviation_translation is None
    assert quality.executed_deviation_rotation is None


def test_it_refuses_what_is_not_an_optimus_dataset(noisy_dataset: Path, tmp_path: Path):
    with pytest.raises(FileNotFoundError, match="not a LeRobot v3 dataset"):
        measure_demo_quality(tmp_path)
    foreign = tmp_path / "foreign"
    shutil.copytree(noisy_dataset, foreign)
    for path in (foreign / "meta" / "episodes").rglob("*.parquet"):
        frame = pd.read_parquet(path)
        frame.drop(columns=[c for c in frame.columns if c.startswith("gen/")]).to_parquet(path)
    with pytest.raises(ValueError, match="not made by optimus-datagen"):
        measure_demo_quality(foreign)


def test_frames_missing_an_episode_are_reported_corrupt(noisy_dataset: Path, tmp_path: Path):
    broken = tmp_path / "broken"
    shutil.copytree(noisy_dataset, broken)
    for path in (broken / "data").rglob("*.parquet"):
        table = pq.read_table(path)
        keep = [i != 1 for i in table.column("episode_index").to_pylist()]
        pq.write_table(table.filter(keep), path)
    with pytest.raises(ValueError, match="corrupt"):
        measure_demo_quality(broken)
