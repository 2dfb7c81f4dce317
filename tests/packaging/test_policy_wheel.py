"""optimus-policy stands alone: no simulator in its requirements or its imports but through
its ``sim`` subpackage, never the planner, and no import cycles between its modules."""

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
    # The TAMP expert baseline is the optimus package's: no extra pulls in the planner.
    assert not any(r.startswith("optimus-tamp") for r in requirements)


def test_training_code_never_imports_the_simulator():
    script = (
        "import sys, optimus_policy, optimus_policy.train, optimus_policy.checkpoints\n"
        "from optimus_policy.transformer_gmm import modeling_transformer_gmm\n"
        "from optimus_policy.transformer_gmm import processor_transformer_gmm\n"
        "from optimus_policy.bc_mlp import modeling_bc_mlp\n"
        "from optimus_policy.bc_rnn import modeling_bc_rnn\n"
        "from optimus_policy.bet import modeling_bet\n"
        "from optimus_policy.evaluation import evaluate\n"
        "from optimus_policy import selection, averaging\n"
        "from optimus_policy.cli import train, evaluate, select, average\n"
        "bad = [m for m in ('optimus_envs', 'optimus_tamp', 'mujoco') if m in sys.modules]\n"
        "print(bad)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == "[]"


def _graph():
    grimp = pytest.importorskip("grimp")  # installed with import-linter (dev group)
    return grimp.build_graph("optimus_policy", "optimus_envs", "optimus_tamp", cache_dir=None)


def _imports(graph, module: str) -> set[str]:
    return graph.find_modules_directly_imported_by(module)


def test_only_the_sim_subpackage_imports_the_simulator_and_nothing_the_planner():
    graph = _graph()
    ours = {m for m in graph.modules if m.split(".")[0] == "optimus_policy"}
    importers = {
        external: {m for m in ours if any(i.split(".")[0] == external for i in _imports(graph, m))}
        for external in ("optimus_envs", "optimus_tamp")
    }
    assert importers["optimus_tamp"] == set()
    assert importers["optimus_envs"]
    assert all(
        m == "optimus_policy.sim" or m.startswith("optimus_policy.sim.")
        for m in importers["optimus_envs"]
    )


def test_the_package_s_modules_import_each_other_without_cycles():
    graph = _graph()
    ours = sorted(m for m in graph.modules if m.split(".")[0] == "optimus_policy")
    edges = {m: {i for i in _imports(graph, m) if i in ours} for m in ours}
    # Depth-first search for a back edge; on one, report the cycle it closes.
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(module: str) -> list[str] | None:
        state[module] = 1
        path.append(module)
        for target in sorted(edges[module]):
            if state.get(target) == 1:
                return [*path[path.index(target) :], target]
            if target not in state and (cycle := visit(target)):
                return cycle
        state[module] = 2
        path.pop()
        return None

    for module in ours:
        if module not in state:
            cycle = visit(module)
            assert cycle is None, " -> ".join(cycle)
