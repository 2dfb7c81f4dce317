"""``optimus-datagen`` answers a user's mistake with one line and exit status 2."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from optimus_tamp.datagen.cli import main


def test_an_unknown_env_id_is_one_line_listing_the_valid_ids():
    command = ["-m", "optimus_tamp.datagen.cli", "--env", "Optimus/Nope-v0", "--num-demos", "1"]
    result = subprocess.run(
        [sys.executable, *command, "--out", "/tmp/never-written"],
        capture_output=True,
        text=True,
        timeout=120,
        env=os.environ | {"HF_HUB_OFFLINE": "1"},
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    (line,) = [ln for ln in result.stderr.splitlines() if "error:" in ln]
    assert line.startswith("optimus-datagen: error: Unknown environment id 'Optimus/Nope-v0'")
    assert "Optimus/Stack-v0" in line and "Optimus/ShelfPick-72-v0" in line


def test_bad_settings_exit_2_with_the_fix(tmp_path, capsys):
    with pytest.raises(SystemExit) as exited:
        main(["--env", "Optimus/Stack-v0", "--num-demos", "0", "--out", str(tmp_path / "d")])
    assert exited.value.code == 2
    assert "--num-demos must be at least 1" in capsys.readouterr().err


def test_a_traceback_is_one_variable_away(tmp_path, monkeypatch):
    monkeypatch.setenv("OPTIMUS_TRACEBACK", "1")
    with pytest.raises(ValueError, match="--num-demos"):
        main(["--env", "Optimus/Stack-v0", "--num-demos", "0", "--out", str(tmp_path / "d")])
