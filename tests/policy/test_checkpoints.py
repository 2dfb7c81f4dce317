"""optimus_policy.checkpoints: paths, metadata, EMA weights and loading of a real run's
checkpoints (conftest's ``trained_run``: a lowdim Transformer-GMM with an EMA of 0.9,
saved after each of its two steps)."""

import json
import shutil

import pytest
import torch

from optimus_policy.acting import ActingOverrides
from optimus_policy.checkpoints import (
    acting_weights,
    checkpoint_info,
    checkpoint_step,
    copy_checkpoint,
    last_checkpoint,
    load_policy,
    pretrained_dir,
    read_train_config,
    read_weights,
    run_checkpoints,
)
from optimus_policy.errors import CheckpointError, CheckpointNotFoundError, OptimusPolicyError

from .conftest import make_policy


def test_a_run_a_checkpoint_and_a_pretrained_directory_name_the_same_files(trained_run):
    last = trained_run / "checkpoints" / "last" / "pretrained_model"
    assert pretrained_dir(trained_run) == last == last_checkpoint(trained_run)
    first = trained_run / "checkpoints" / "000001"
    assert pretrained_dir(first) == first / "pretrained_model"
    assert pretrained_dir(first / "pretrained_model") == first / "pretrained_model"
    assert [c.name for c in run_checkpoints(trained_run)] == ["000001", "000002"]
    assert checkpoint_step(first / "pretrained_model") == 1 and checkpoint_step(last) == 2
    assert read_train_config(last)["steps"] == 2


def test_nothing_there_is_refused_naming_what_to_pass(tmp_path):
    with pytest.raises(CheckpointNotFoundError, match="Pass a pretrained_model directory"):
        pretrained_dir(tmp_path / "nowhere")
    with pytest.raises(FileNotFoundError, match="no numbered checkpoints"):
        run_checkpoints(tmp_path)
    assert last_checkpoint(tmp_path) is None


def test_the_metadata_says_what_the_checkpoint_is(trained_run):
    info = checkpoint_info(trained_run)
    assert (info.policy_type, info.preset, info.step) == ("optimus_transformer_gmm", "lowdim", 2)
    assert info.ema_decay == 0.9 and info.has_ema and info.acting_weights == "ema"
    assert info.selected_from is None and info.averaged_from is None


def test_a_policy_acts_with_the_ema_weights_its_file_holds_or_with_the_training_ones(
    trained_run, tmp_path
):
    ema, training = acting_weights(trained_run), acting_weights(trained_run, "training")
    assert ema.keys() == training.keys() and not any(k.startswith("ema.") for k in ema)
    assert any(not torch.equal(ema[k], training[k]) for k in ema)  # two updates moved them
    for overrides, expected in ((None, ema), (ActingOverrides(no_ema=True), training)):
        loaded = load_policy(trained_run, "cpu", overrides)
        assert not loaded.policy.training
        for name, parameter in loaded.policy.named_parameters():
            assert torch.equal(parameter, expected[name]), name

    # A copy fixed to the training weights acts with them; the source keeps its config.
    source = pretrained_dir(trained_run)
    before = (source / "config.json").read_text()
    copy = copy_checkpoint(source, tmp_path / "copy", act_with_ema=False)
    assert checkpoint_info(copy).acting_weights == "training"
    assert (source / "config.json").read_text() == before
    assert (copy / "model.safetensors").read_bytes() == (source / "model.safetensors").read_bytes()
    loaded = load_policy(copy, "cpu")
    for name, parameter in loaded.policy.named_parameters():
        assert torch.equal(parameter, training[name]), name


def test_ema_weights_of_a_policy_trained_without_them_are_refused(tmp_path):
    make_policy(preset="lowdim").save_pretrained(tmp_path / "plain")
    assert checkpoint_info(tmp_path / "plain").acting_weights == "training"
    with pytest.raises(CheckpointError, match="trained without an EMA"):
        acting_weights(tmp_path / "plain", "ema")


def test_a_damaged_or_missing_model_file_names_the_fix(trained_run, tmp_path):
    copy = tmp_path / "pretrained_model"
    shutil.copytree(pretrained_dir(trained_run), copy)
    weights = copy / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[: weights.stat().st_size // 2])
    for load in (lambda: load_policy(copy, "cpu"), lambda: read_weights(copy)):
        with pytest.raises(CheckpointError, match=r"cut off while saving.*another checkpoint"):
            load()
    with pytest.raises(ValueError):  # the builtin it derives from, for older callers
        load_policy(copy, "cpu")

    weights.unlink()
    with pytest.raises(CheckpointNotFoundError, match=r"no model\.safetensors: .* not saved"):
        load_policy(copy, "cpu")
    with pytest.raises(OptimusPolicyError):
        read_weights(copy)
    json.loads((copy / "config.json").read_text())  # the rest of the copy is intact
