"""The README and the docs site: short, starting with CI's commands, and true to the code."""

import importlib.util
import sys
from pathlib import Path

import optimus_envs

ROOT = Path(__file__).parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
# CI's contract (.ci/run runs the second one exactly): the README starts with both.
SETUP_COMMANDS = (
    "python3 -m pip install -q uv && uv run --locked optimus quickstart",
    "python3 -m pip install -q uv && uv run --locked pytest -n 2",
)


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = module
    spec.loader.exec_module(module)
    return module


def test_the_readme_is_short():
    assert README.stat().st_size <= 8192, "README.md must stay within 8 KB; move detail to docs/"


def test_the_readme_begins_with_the_two_setup_commands():
    lines = README.read_text().splitlines()
    assert lines[0].startswith("# ")
    body = [line for line in lines[1:] if line.strip()]
    assert body[0] == "```bash"
    for line, command in zip(body[1:3], SETUP_COMMANDS, strict=True):
        assert line.startswith(command), line
    assert body[3] == "```"


def test_ci_runs_the_readmes_test_command():
    assert SETUP_COMMANDS[1] in (ROOT / ".ci" / "run").read_text().splitlines()


def test_every_registered_id_is_documented():
    page = (DOCS / "envs.md").read_text()
    missing = [env_id for env_id in optimus_envs.ENV_IDS if f"`{env_id}`" not in page]
    assert not missing, f"docs/envs.md does not document {missing}"


def test_the_env_tables_match_the_code():
    """docs/envs.md's generated section is what docs/gen_env_tables.py writes today."""
    generator = _load(DOCS / "gen_env_tables.py")
    page = generator.PAGE.read_text()
    assert generator.render(page) == page, (
        "docs/envs.md is out of date: run uv run python docs/gen_env_tables.py"
    )
