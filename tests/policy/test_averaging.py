"""Checkpoint averaging (``optimus-average``, and ``average(AverageConfig)`` as a library
call): a policy from the mean of a run's checkpoint weights."""

import json

import pytest
import torch
from safetensors.torch import load_file, save_file

from optimus_policy.averaging import AverageConfig, average, average_checkpoints
from optimus_policy.errors import ConfigError

from .conftest import make_policy
from .synthetic import train_lowdim_run


def _saved(tmp_path, name, seed, **overrides):
    torch.manual_seed(seed)
    directory = tmp_path / name / "pretrained_model"
    make_policy(preset="lowdim", **overrides).save_pretrained(directory)
    return directory.parent


def test_a_real_run_averages_into_a_loadable_policy(tmp_path):
    """Two checkpoints of one lerobot-train run, averaged through ``optimus average``."""
    from optimus_cli.main import main as optimus_main
    from optimus_policy.checkpoints import load_policy

    run = train_lowdim_run(tmp_path, save_freq=1)
    assert optimus_main(["average", "--run", str(run), "--last", "2"]) == 0
    out = run / "averaged" / "last2" / "pretrained_model"
    sources = [run / "checkpoints" / s / "pretrained_model" for s in ("000001", "000002")]
    assert json.loads((out / "averaged_from.json").read_text()) == [str(s) for s in sources]
    first, second = (load_file(s / "model.safetensors") for s in sources)
    averaged = load_file(out / "model.safetensors")
    assert averaged.keys() == second.keys()
    moved = [k for k in second if not torch.equal(first[k], second[k])]
    assert moved  # a training step changed the weights, so the average is a new model
    for key in moved:
        torch.testing.assert_close(averaged[key], (first[key] + second[key]) / 2)
    loaded = load_policy(out, "cpu")
    policy = loaded.policy
    preprocessor = loaded.preprocessor
    assert preprocessor is not None
    assert torch.equal(dict(policy.state_dict())[moved[0]], averaged[moved[0]])

    # The library call: the same checkpoints, named one by one, give the same average.
    steps = [run / "checkpoints" / s for s in ("000001", "000002")]
    result = average(AverageConfig(checkpoints=tuple(steps), out=tmp_path / "again"))
    assert result.checkpoints == steps and result.out == tmp_path / "again"
    again = load_file(result.out / "model.safetensors")
    assert all(torch.equal(again[k], averaged[k]) for k in averaged)


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({}, "pass exactly one of them"),
        ({"run": "run", "checkpoints": ("a", "b")}, "pass exactly one of them"),
        ({"run": "run", "last": 1}, "--last must be at least 2"),
        ({"checkpoints": ("a", "b")}, "--checkpoints needs --out"),
    ],
)
def test_an_average_config_that_cannot_work_is_refused_naming_the_fix(fields, match):
    with pytest.raises(ConfigError, match=match):
        AverageConfig(**fields)


def test_checkpoints_of_different_models_are_refused(tmp_path):
    one, other = _saved(tmp_path, "a", 0), _saved(tmp_path, "b", 1, dropout=0.0)
    with pytest.raises(ValueError, match="another config"):
        average_checkpoints([one, other], tmp_path / "out")


def test_differing_integer_tensors_are_refused(tmp_path):
    one, other = _saved(tmp_path, "a", 0), _saved(tmp_path, "b", 1)
    for directory, value in ((one, 0), (other, 1)):
        path = directory / "pretrained_model" / "model.safetensors"
        state = load_file(path)
        state["step_counter"] = torch.tensor([value])
        save_file(state, path)
    with pytest.raises(ValueError, match="'step_counter' differs"):
        average_checkpoints([one, other], tmp_path / "out")


def test_one_checkpoint_or_a_missing_model_fails_clearly(tmp_path):
    one = _saved(tmp_path, "a", 0)
    with pytest.raises(ValueError, match="at least two"):
        average_checkpoints([one], tmp_path / "out")
    with pytest.raises(FileNotFoundError, match=r"No policy checkpoint at .*nowhere"):
        average_checkpoints([one, tmp_path / "nowhere"], tmp_path / "out")
