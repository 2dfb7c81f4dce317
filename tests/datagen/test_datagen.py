"""Data generation end to end: stock LeRobot loads it, HDF5 layout, kill -9 and resume."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import h5py
import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from optimus_tamp.datagen.cli import build_parser, config_from_args
from optimus_tamp.datagen.config import (
    DATASET_SETTINGS_NAME,
    DatagenConfig,
    check_or_write_identity,
)
from optimus_tamp.datagen.generate import HDF5_NAME, SUMMARY_NAME, generate

NUM_DEMOS = 4
# Small shards, so that resuming and LeRobot's merge of several shards are exercised.
ARGS = [
    "--env",
    "Optimus/Stack-v0",
    "--num-demos",
    str(NUM_DEMOS),
    "--seed",
    "3",
    "--plan-shard-size",
    "2",
    "--render-shard-size",
    "2",
]


def _datagen(out: Path, *extra: str, wait: bool = True) -> subprocess.Popen:
    command = [sys.executable, "-m", "optimus_tamp.datagen.cli", *ARGS, "--out", str(out), *extra]
    # As a user would run it: no MUJOCO_GL preset (the package must choose EGL itself).
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"} | {"HF_HUB_OFFLINE": "1"}
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        start_new_session=True,  # so kill -9 reaches the spawned workers too
    )
    if wait:
        output, _ = process.communicate(timeout=600)
        assert process.returncode == 0, output
    return process


def _sim_states(root: Path) -> np.ndarray:
    dataset = LeRobotDataset("optimus/Stack-v0", root=root, video_backend="pyav")
    return np.array(dataset.hf_dataset.data.table.column("sim_state").to_pylist())


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("reference") / "stack"
    _datagen(out, "--format", "hdf5")
    return out


def test_stock_lerobot_loads_it_with_delta_timestamps(reference):
    window = [-0.35, -0.3, -0.25, -0.2, -0.15, -0.1, -0.05, 0.0]
    dataset = LeRobotDataset(
        "optimus/Stack-v0",
        root=reference,
        delta_timestamps={
            "observation.images.front": window,
            "observation.state": window,
            "action": [0.0],
        },
        video_backend="pyav",
    )
    assert dataset.num_episodes == NUM_DEMOS and dataset.fps == 20
    last = dataset[len(dataset) - 1]  # from the second shard's video file
    assert last["episode_index"] == NUM_DEMOS - 1
    sample = dataset[5]
    assert sample["observation.images.front"].shape == (8, 3, 84, 84)
    assert sample["observation.images.wrist"].shape == (3, 84, 84)
    assert sample["observation.state"].shape == (8, 9)
    assert sample["observation.images.front_is_pad"].sum() == 2  # frame 5 of 8: 2 padded
    assert sample["task"] == "stack the blocks bottom to top: red, green"
    episodes = dataset.meta.episodes
    assert list(episodes["gen/seed"]) == sorted(episodes["gen/seed"])
    assert set(episodes["gen/split"]) <= {"train", "validation"}
    assert list(episodes["gen/split"]).count("validation") == 1  # 10% of 4, rounded, >= 1
    assert all(
        json.loads(k)["obs_type"] == "pixels_agent_pos_state" for k in episodes["gen/env_kwargs"]
    )
    summary = json.loads((reference / SUMMARY_NAME).read_text())
    assert summary["kept"] == NUM_DEMOS and summary["succeeded"] >= NUM_DEMOS
    assert summary["kept_replanned"] == sum(r > 0 for r in episodes["gen/replans"])
    # Counted again from the labels LeRobot stored: at least one grasp and one release.
    table = dataset.hf_dataset.data.table
    closed = np.array(table.column("action").to_pylist())[:, -1] > 0
    index = np.array(table.column("episode_index").to_pylist())
    changes = [np.count_nonzero(np.diff(closed[index == e])) for e in range(NUM_DEMOS)]
    assert summary["kept_gripper_changes_mean"] == pytest.approx(np.mean(changes))
    assert min(changes) >= 2


def test_validation_episodes_can_be_selected(reference):
    full = LeRobotDataset("optimus/Stack-v0", root=reference, video_backend="pyav")
    validation = [
        int(i)
        for i, split in zip(
            full.meta.episodes["episode_index"], full.meta.episodes["gen/split"], strict=True
        )
        if split == "validation"
    ]
    subset = LeRobotDataset(
        "optimus/Stack-v0", root=reference, episodes=validation, video_backend="pyav"
    )
    assert subset.num_episodes == len(validation) == 1


def _render_error(env, table, state_index, image) -> float:
    state = np.array(table.column("sim_state")[state_index].as_py())
    obs, _ = env.reset(options={"sim_state": state})
    return float(np.abs(image * 255.0 - obs["pixels"]["wrist"].astype(float)).mean())


def test_every_frame_restores_exactly_and_matches_its_video(reference):
    dataset = LeRobotDataset("optimus/Stack-v0", root=reference, video_backend="pyav")
    table = dataset.hf_dataset.data.table
    state_env = gym.make("Optimus/Stack-v0", obs_type="state")
    for index in (0, 37, len(dataset) - 1):
        state = np.array(table.column("sim_state")[index].as_py())
        obs, _ = state_env.reset(options={"sim_state": state})
        stored = np.array(table.column("observation.environment_state")[index].as_py())
        np.testing.assert_allclose(obs["environment_state"], stored, atol=1e-6)
        np.testing.assert_allclose(
            obs["agent_pos"], np.array(table.column("observation.state")[index].as_py()), atol=1e-6
        )
    # Video frames line up with their states: re-rendering a frame's own simulator state
    # matches its decoded wrist image (AV1 costs about 2.5 grey levels) better than the
    # states three steps either side, while the arm moves.
    pixel_env = gym.make("Optimus/Stack-v0", obs_type="pixels_agent_pos_state")
    start = int(dataset.meta.episodes["dataset_from_index"][1])
    for index in (start + 10, start + 40):
        image = dataset[index]["observation.images.wrist"].numpy().transpose(1, 2, 0)
        own = _render_error(pixel_env, table, index, image)
        assert own < 4.0
        assert own < _render_error(pixel_env, table, index - 3, image)
        assert own < _render_error(pixel_env, table, index + 3, image)


def test_hdf5_has_the_robomimic_layout(reference):
    with h5py.File(reference / HDF5_NAME, "r") as handle:
        data = handle["data"]
        assert sorted(data) == [f"demo_{i}" for i in range(NUM_DEMOS)]
        env_args = json.loads(data.attrs["env_args"])
        assert env_args["env_name"] == "Optimus/Stack-v0" and "env_kwargs" in env_args
        total = 0
        for name in data:
            demo = data[name]
            n = int(demo.attrs["num_samples"])
            total += n
            assert demo["actions"].shape == (n, 7) and demo["states"].shape[0] == n
            assert demo["obs/front_image"].shape == (n, 84, 84, 3)
            assert demo["obs/front_image"].dtype == np.uint8
            assert demo["obs/agent_pos"].shape == (n, 9)
            assert demo["dones"][-1] == 1 and demo["rewards"][-1] == 0.0
            # robomimic's SequenceDataset loads next_obs by default: obs shifted by one.
            assert set(demo["next_obs"]) == set(demo["obs"])
            for key in demo["obs"]:
                assert demo["next_obs"][key].shape == demo["obs"][key].shape, key
                assert np.array_equal(demo["next_obs"][key][:-1], demo["obs"][key][1:]), key
        assert int(data.attrs["total"]) == total
        train = {n.decode() for n in handle["mask/train"][:]}
        valid = {n.decode() for n in handle["mask/valid"][:]}
        assert train | valid == set(data) and not train & valid


def test_killed_run_resumes_to_the_same_dataset(tmp_path, reference):
    """kill -9 mid-run (two workers), rerun the same command: the same episodes as the
    uninterrupted one-worker reference, none lost, none doubled."""
    out = tmp_path / "stack"
    work = out.parent / f".{out.name}.datagen"
    process = _datagen(out, "--workers", "2", wait=False)
    deadline = time.time() + 300
    while time.time() < deadline and process.poll() is None:
        committed = [p for p in (work / "plan").glob("shard-*")] if work.exists() else []
        if committed:
            break
        time.sleep(0.2)
    assert process.poll() is None, "finished before it could be killed"
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    assert not (out / "meta").exists()
    _datagen(out, "--workers", "2")
    resumed = _sim_states(out)
    assert np.array_equal(resumed, _sim_states(reference))
    dataset = LeRobotDataset("optimus/Stack-v0", root=out, video_backend="pyav")
    assert sorted(set(dataset.meta.episodes["gen/seed"])) == list(dataset.meta.episodes["gen/seed"])
    assert not work.exists()
    # Running the finished command again changes nothing.
    _datagen(out)
    assert np.array_equal(_sim_states(out), resumed)
    # Asking it for the robomimic file it was not made with fails rather than skip it.
    hdf5 = config_from_args(
        build_parser().parse_args([*ARGS, "--out", str(out), "--format", "hdf5"])
    )
    with pytest.raises(FileExistsError, match=f"without {HDF5_NAME}"):
        generate(hdf5)


def test_the_dataset_records_its_settings_and_refuses_others(reference):
    def config(*extra: str) -> DatagenConfig:
        return config_from_args(build_parser().parse_args([*ARGS, "--out", str(reference), *extra]))

    recorded = json.loads((reference / DATASET_SETTINGS_NAME).read_text())
    assert recorded == json.loads(json.dumps(config().dataset_settings()))
    assert (recorded["seed"], recorded["num_demos"], recorded["action_noise"]) == (
        3,
        NUM_DEMOS,
        0.0,
    )
    # The same settings (other workers) find the finished dataset and leave it as it is.
    before = (reference / SUMMARY_NAME).read_text()
    assert generate(config("--workers", "2", "--format", "hdf5")).kept == NUM_DEMOS
    assert (reference / SUMMARY_NAME).read_text() == before
    # Other settings would make other episodes: refused, naming what differs.
    with pytest.raises(FileExistsError, match=re.escape("action_noise: 0.0 there, 0.05 asked")):
        generate(config("--action-noise", "0.05"))
    with pytest.raises(FileExistsError, match="plan_budget_s"):
        generate(config("--plan-budget", "2"))


def test_resuming_with_other_settings_fails_loudly(tmp_path):
    config = DatagenConfig(env_id="Optimus/Stack-v0", num_demos=2, out=tmp_path / "d", seed=1)
    check_or_write_identity(config)
    other = DatagenConfig(env_id="Optimus/Stack-v0", num_demos=2, out=tmp_path / "d", seed=2)
    with pytest.raises(ValueError, match="seed"):
        check_or_write_identity(other)


def test_the_dataset_follows_the_schema_module(reference):
    """The contract between the writer and every reader (optimus_envs.dataset_schema)."""
    from dataclasses import astuple

    import pandas as pd
    import pyarrow.parquet as pq

    from optimus_envs import dataset_schema as schema

    episodes = pd.concat(
        [pd.read_parquet(p) for p in sorted((reference / "meta" / "episodes").rglob("*.parquet"))]
    )
    for column in astuple(schema.EPISODE_COLUMNS):
        assert column in episodes.columns, column
    columns = schema.EPISODE_COLUMNS
    assert set(episodes[columns.split]) == {schema.TRAIN_SPLIT, schema.VALIDATION_SPLIT}
    env_id = episodes[columns.env_id].iloc[0]
    env = gym.make(env_id, **json.loads(episodes[columns.env_kwargs].iloc[0]))
    try:
        expected = schema.dataset_features(env)
        sim_state_size = env.unwrapped.sim_state_size
    finally:
        env.close()
    features = json.loads((reference / "meta" / "info.json").read_text())["features"]
    assert any(key.startswith(schema.IMAGE_KEY_PREFIX) for key in expected)
    for key, feature in expected.items():
        assert features[key]["dtype"] == feature["dtype"], key
        assert tuple(features[key]["shape"]) == tuple(feature["shape"]), key
        assert features[key]["names"] == feature["names"], key
    assert expected[schema.SIM_STATE_KEY]["shape"] == (sim_state_size,)
    data = pq.read_table(sorted((reference / "data").rglob("*.parquet"))[0])
    for key in (schema.STATE_KEY, schema.ENVIRONMENT_STATE_KEY, schema.ACTION_KEY):
        assert key in data.column_names
    assert len(data.column(schema.SIM_STATE_KEY)[0].as_py()) == sim_state_size


def test_robomimic_reads_the_hdf5_with_its_defaults(reference):
    """robomimic's own SequenceDataset, as its training scripts build it (next_obs on)."""
    robomimic_dataset = pytest.importorskip("robomimic.utils.dataset")
    obs_utils = pytest.importorskip("robomimic.utils.obs_utils")

    obs_utils.initialize_obs_utils_with_obs_specs(
        {"obs": {"low_dim": ["agent_pos", "environment_state"], "rgb": ["front_image"]}}
    )
    dataset = robomimic_dataset.SequenceDataset(
        hdf5_path=str(reference / HDF5_NAME),
        obs_keys=("agent_pos", "environment_state", "front_image"),
        dataset_keys=("actions", "rewards", "dones"),
        seq_length=10,
        filter_by_attribute="train",
    )
    sample = dataset[0]
    assert sample["actions"].shape == (10, 7)
    assert sample["obs"]["agent_pos"].shape == (10, 9)
    assert sample["next_obs"]["front_image"].shape[-3:] in ((84, 84, 3), (3, 84, 84))
    assert len(dataset) > 0


def test_the_policy_readers_use_the_schema_names():
    """The policy package installs without the simulator, so its readers keep their own
    copies of the schema's names; this pins them to optimus_envs.dataset_schema."""
    import inspect

    from optimus_envs import dataset_schema as schema
    from optimus_policy import splits
    from optimus_policy.evaluation import problems

    assert schema.EPISODE_COLUMNS.split == splits.SPLIT_COLUMN
    assert problems.SIM_STATE_KEY == schema.SIM_STATE_KEY
    source = inspect.getsource(problems) + inspect.getsource(splits)
    for column in (schema.EPISODE_COLUMNS.env_id, schema.EPISODE_COLUMNS.env_kwargs):
        assert f'"{column}"' in source
    assert f'"{schema.EPISODE_COLUMNS.seed}"' in source
    for split in (schema.TRAIN_SPLIT, schema.VALIDATION_SPLIT):
        assert f'"{split}"' in inspect.getsource(splits)
