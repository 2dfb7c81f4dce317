"""optimus-policy stands alone: no simulator in its requirements or its imports."""

import shutil
import subprocess
import sys
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "packages" / "optimus_policy"


@pytest.mark.skipif(shutil.which("uv") is None, reason="needs the uv binary")
def test_wheel_requires_the_simulator_only_as_an_extra(tmp_path):
    subprocess.run(
        ["uv", "build", "--wheel", "--out-dir", str(tmp_path), str(PACKAGE)],
        check=True,
        capture_output=True,
        cwd=tmp_path,
        timeout=600,
    )
    (wheel,) = tmp_path.glob("optimus_policy-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        metadata_name = next(n for n in names if n.endswith("METADATA"))
        metadata = Parser().parsestr(archive.read(metadata_name).decode())
    sources = {str(p.relative_to(PACKAGE / "src")) for p in (PACKAGE / "src").rglob("*.py")}
    assert sources <= names
    requirements = metadata.get_all("Requires-Dist")
    core = [r for r in requirements if "extra ==" not in r]
    assert any(r.startswith("lerobot") for r in core)
    assert not any(r.startswith(("optimus-envs", "optimus-tamp", "mujoco")) for r in core)
    assert any(r.startswith("optimus-envs") and "extra == 'sim'" in r for r in requirements)


def test_training_code_never_imports_the_simulator():
    script = (
        "import sys, optimus_policy, optimus_policy.train\n"
        "from optimus_policy.transformer_gmm import modeling_transformer_gmm\n"
        "from optimus_policy.transformer_gmm import processor_transformer_gmm\n"
        "from optimus_policy.bc_mlp import modeling_bc_mlp\n"
        "from optimus_policy.bc_rnn import modeling_bc_rnn\n"
        "from optimus_policy.bet import modeling_bet\n"
        "from optimus_policy.evaluation import cli\n"
        "bad = [m for m in ('optimus_envs', 'optimus_tamp', 'mujoco') if m in sys.modules]\n"
        "print(bad)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == "[]"
