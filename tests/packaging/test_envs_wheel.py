"""optimus-envs installs on its own: its wheel, in a fresh venv, runs an env.

This resolves the wheel's declared dependencies from the package registry (uv's cache
makes it quick), so a missing dependency or data file in the wheel fails here.
"""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "packages" / "optimus_envs"

pytestmark = pytest.mark.skipif(shutil.which("uv") is None, reason="needs the uv binary")


def _run(*args: str, cwd: Path) -> str:
    result = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def test_wheel_contains_every_module(tmp_path):
    _run("uv", "build", "--wheel", "--out-dir", str(tmp_path), str(PACKAGE), cwd=tmp_path)
    (wheel,) = tmp_path.glob("optimus_envs-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    sources = {str(p.relative_to(PACKAGE / "src")) for p in (PACKAGE / "src").rglob("*.py")}
    assert sources <= names


def test_wheel_runs_in_a_fresh_venv(tmp_path):
    _run("uv", "build", "--wheel", "--out-dir", str(tmp_path), str(PACKAGE), cwd=tmp_path)
    (wheel,) = tmp_path.glob("optimus_envs-*.whl")
    venv = tmp_path / "venv"
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    _run("uv", "venv", "--python", version, str(venv), cwd=tmp_path)
    python = venv / "bin" / "python"
    _run("uv", "pip", "install", "--python", str(python), str(wheel), cwd=tmp_path)
    script = (
        "import gymnasium as gym, optimus_envs;"
        "env = gym.make('Optimus/Stack-v0');"
        "obs, _ = env.reset(seed=0);"
        "obs = env.step(env.action_space.sample())[0];"
        "print(sorted(obs['pixels']), obs['agent_pos'].shape)"
    )
    out = _run(str(python), "-c", script, cwd=tmp_path)
    assert "['front', 'wrist'] (9,)" in out
