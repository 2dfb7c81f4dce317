"""``optimus-datagen --tcp-relative-state``: recorded, named, and rebuilt by evaluation."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

import optimus_envs
from optimus_policy.evaluation.problems import dataset_env_kwargs
from optimus_tamp.datagen.config import DatagenConfig


def _datagen(out: Path, *extra: str) -> None:
    command = [sys.executable, "-m", "optimus_tamp.datagen.cli", "--env", "Optimus/Stack-v0"]
    command += ["--num-demos", "2", "--seed", "11", "--cameras", "none", "--out", str(out)]
    done = subprocess.run(
        [*command, *extra],
        capture_output=True,
        text=True,
        timeout=600,
        env=os.environ | {"HF_HUB_OFFLINE": "1"},
    )
    assert done.returncode == 0, done.stdout + done.stderr


def _column(root: Path, name: str) -> np.ndarray:
    table = pq.read_table(sorted((root / "data").rglob("*.parquet")), columns=[name])
    return np.array(table.column(name).to_pylist())


def test_a_state_dataset_records_the_tcp_relative_positions(tmp_path: Path):
    out = tmp_path / "stack"
    _datagen(out, "--tcp-relative-state")
    # The option changes what is observed, not what happens: the same seed gives the same
    # episodes, and the poses are recorded as without it.
    _datagen(tmp_path / "plain")
    for name in ("sim_state", "action", "observation.state"):
        np.testing.assert_array_equal(_column(out, name), _column(tmp_path / "plain", name))
    np.testing.assert_array_equal(
        _column(out, "observation.environment_state")[:, :14],
        _column(tmp_path / "plain", "observation.environment_state"),
    )

    feature = json.loads((out / "meta" / "info.json").read_text())["features"][
        "observation.environment_state"
    ]
    assert feature["shape"] == [20]
    assert feature["names"][14:17] == [
        "cube_0_x_from_tcp",
        "cube_0_y_from_tcp",
        "cube_0_z_from_tcp",
    ]
    env_id, kwargs = dataset_env_kwargs(out)
    assert kwargs["tcp_relative_state"] is True

    table = pq.read_table(
        sorted((out / "data").rglob("*.parquet")),
        columns=["observation.state", "observation.environment_state", "sim_state"],
    )
    states = np.array(table.column("observation.environment_state").to_pylist())
    tcp = np.array(table.column("observation.state").to_pylist())[:, :3]
    for slot in range(2):
        np.testing.assert_allclose(
            states[:, 14 + 3 * slot : 17 + 3 * slot],
            states[:, 7 * slot : 7 * slot + 3] - tcp,
            atol=1e-5,
        )
    # optimus-eval's env, made from the dataset's own record, observes the same state.
    env = optimus_envs.make(env_id, **kwargs)
    for index in (0, len(states) // 2, len(states) - 1):
        obs, _ = env.reset(
            options={"sim_state": np.array(table.column("sim_state")[index].as_py())}
        )
        np.testing.assert_allclose(obs["environment_state"], states[index], atol=1e-6)


def test_without_the_option_an_interrupted_run_of_before_still_resumes(tmp_path: Path):
    # The identity of a run without the option has no new key, so one started before the
    # option existed compares equal and resumes.
    config = DatagenConfig(env_id="Optimus/Stack-v0", num_demos=2, out=tmp_path / "d")
    assert "tcp_relative_state" not in config.identity()
    assert "tcp_relative_state" not in config.env_kwargs("state")
    relative = DatagenConfig(
        env_id="Optimus/Stack-v0", num_demos=2, out=tmp_path / "d", tcp_relative_state=True
    )
    assert relative.identity()["tcp_relative_state"] is True
    assert relative.env_kwargs("pixels_agent_pos_state")["tcp_relative_state"] is True
