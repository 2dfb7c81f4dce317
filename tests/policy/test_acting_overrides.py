"""``optimus-eval``'s acting flags reach the loaded policy (optimus_policy.acting)."""

from __future__ import annotations

import pytest
import torch

from optimus_policy.acting import ActingOverrides
from optimus_policy.checkpoints import load_policy
from optimus_policy.cli.evaluate import build_parser
from optimus_policy.common.cpu_features import bf16_convolutions_supported
from optimus_policy.common.packed_trunk import packing_supported
from optimus_policy.common.processor import make_optimus_pre_post_processors

from .conftest import make_policy


def _save_checkpoint(policy, directory) -> None:
    """A checkpoint as lerobot-train writes it: the policy and its processors."""
    stats = {
        "observation.state": {"mean": torch.zeros(9), "std": torch.ones(9)},
        "observation.environment_state": {"mean": torch.zeros(14), "std": torch.ones(14)},
        "action": {"mean": torch.zeros(7), "std": torch.ones(7)},
    }
    policy.save_pretrained(directory)
    for processor in make_optimus_pre_post_processors(policy.config, stats):
        processor.save_pretrained(directory)


@pytest.mark.skipif(not packing_supported(), reason="PyTorch built without oneDNN")
@pytest.mark.skipif(
    not bf16_convolutions_supported(),
    reason="this CPU cannot pack bf16 convolutions (no AVX-512 BW/VL/DQ or AVX-NE-CONVERT)",
)
def test_a_bfloat16_trunk_is_applied_to_a_saved_camera_policy(tmp_path):
    _save_checkpoint(make_policy(num_layers=1), tmp_path / "camera")
    loaded = load_policy(tmp_path / "camera", "cpu")
    policy = loaded.policy
    config = loaded.config
    encoders = policy.transformer.features.encoders.values()
    assert config.cpu_encoder_dtype == "float32"
    assert {e.packed_trunk.dtype for e in encoders} == {torch.float32}

    overrides = ActingOverrides(cpu_encoder_dtype="bfloat16")
    loaded = load_policy(tmp_path / "camera", "cpu", overrides)
    policy = loaded.policy
    config = loaded.config
    encoders = policy.transformer.features.encoders.values()
    assert config.cpu_encoder_dtype == "bfloat16"
    assert {e.packed_trunk.dtype for e in encoders} == {torch.bfloat16}


def test_a_trunk_precision_is_refused_where_no_packed_trunk_runs(tmp_path):
    bf16 = ActingOverrides(cpu_encoder_dtype="bfloat16")
    make_policy(preset="lowdim", num_layers=1).save_pretrained(tmp_path / "lowdim")
    with pytest.raises(ValueError, match="no cameras"):
        load_policy(tmp_path / "lowdim", "cpu", bf16)
    config = make_policy(num_layers=1).config
    config.device = "cuda"  # set by --device before the overrides apply
    with pytest.raises(ValueError, match="acts on cuda"):
        bf16.apply(config, tmp_path / "camera")


def test_the_flag_takes_only_the_two_precisions():
    args = build_parser().parse_args(["--dataset", "d", "--cpu-encoder-dtype", "bfloat16"])
    assert args.cpu_encoder_dtype == "bfloat16"
    assert build_parser().parse_args(["--dataset", "d"]).cpu_encoder_dtype is None
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--dataset", "d", "--cpu-encoder-dtype", "float16"])


def test_a_bfloat16_transformer_is_applied_to_a_saved_policy(tmp_path):
    _save_checkpoint(make_policy(preset="lowdim", num_layers=1), tmp_path / "lowdim")
    loaded = load_policy(tmp_path / "lowdim", "cpu")
    policy = loaded.policy
    config = loaded.config
    assert policy.transformer.packed_gpt.dtype == torch.float32
    overrides = ActingOverrides(cpu_transformer_dtype="bfloat16")
    loaded = load_policy(tmp_path / "lowdim", "cpu", overrides)
    policy = loaded.policy
    config = loaded.config
    assert config.cpu_transformer_dtype == "bfloat16"
    assert policy.transformer.packed_gpt.dtype == torch.bfloat16


def test_a_transformer_precision_is_refused_where_no_packed_transformer_runs(tmp_path):
    bf16 = ActingOverrides(cpu_transformer_dtype="bfloat16")
    make_policy("optimus_bc_mlp", preset="lowdim").save_pretrained(tmp_path / "mlp")
    with pytest.raises(ValueError, match="no transformer"):
        load_policy(tmp_path / "mlp", "cpu", bf16)
    config = make_policy(preset="lowdim", num_layers=1).config
    config.device = "cuda"
    with pytest.raises(ValueError, match="acts on cuda"):
        bf16.apply(config, tmp_path / "lowdim")
    args = build_parser().parse_args(["--dataset", "d", "--cpu-transformer-dtype", "bfloat16"])
    assert args.cpu_transformer_dtype == "bfloat16"
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--dataset", "d", "--cpu-transformer-dtype", "float16"])
