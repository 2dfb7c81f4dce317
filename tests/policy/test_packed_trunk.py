"""The packed CPU inference plan of the camera trunk (common/packed_trunk).

Its features must equal the eager trunk's, it must be used only where it is valid (eval,
no gradients), and it must never act with stale weights.
"""

from __future__ import annotations

import copy
import pickle
from pathlib import Path

import pytest
import torch
from torch import nn

from optimus_policy.common.cpu_features import (
    UnsupportedCPUFeatureError,
    bf16_convolutions_supported,
)
from optimus_policy.common.packed_trunk import PackedTrunk, packing_supported
from optimus_policy.common.vision import VisualEncoder

from .conftest import fold_drifted_weights, relative_rms

pytestmark = pytest.mark.skipif(not packing_supported(), reason="PyTorch built without oneDNN")
needs_bf16_convolutions = pytest.mark.skipif(
    not bf16_convolutions_supported(),
    reason="this CPU cannot pack bf16 convolutions (oneDNN needs AVX-512 BW/VL/DQ or "
    "AVX-NE-CONVERT); the bf16 trunk is refused here, which the refusal tests check",
)


def _encoder(seed: int = 0) -> VisualEncoder:
    """An encoder whose BatchNorms hold non-trivial running statistics and affines."""
    torch.manual_seed(seed)
    encoder = VisualEncoder((76, 76))
    with torch.no_grad():
        for module in encoder.modules():
            if isinstance(module, nn.BatchNorm2d):
                module.weight.uniform_(0.5, 1.5)
                module.bias.uniform_(-0.2, 0.2)
        encoder.train()
        for _ in range(3):
            encoder(torch.rand(4, 3, 76, 76))
    return encoder.eval()


def _eager_features(encoder: VisualEncoder, images: torch.Tensor) -> torch.Tensor:
    reference = copy.deepcopy(encoder)
    reference.packed_trunk = None
    with torch.no_grad():
        return reference(images)


def _packed_features(encoder: VisualEncoder, images: torch.Tensor) -> torch.Tensor:
    with torch.inference_mode():
        features = encoder(images)
    assert encoder.packed_trunk._plans, "the packed plan was not used"
    return features


@pytest.mark.parametrize("shape", [(1, 3, 76, 76), (8, 3, 76, 76), (2, 3, 84, 84)])
def test_packed_features_match_the_eager_trunk(shape):
    encoder = _encoder()
    images = torch.rand(*shape, generator=torch.Generator().manual_seed(1))
    eager = _eager_features(encoder, images)
    torch.testing.assert_close(_packed_features(encoder, images), eager, atol=1e-5, rtol=1e-4)


def test_the_plan_is_used_only_in_eval_without_gradients():
    encoder = _encoder()
    images = torch.rand(1, 3, 76, 76)
    encoder.train()
    with torch.no_grad():
        encoder(images)
    assert not encoder.packed_trunk._plans
    encoder.eval()
    features = encoder(images)  # gradients on: the eager trunk, which has a backward
    assert features.requires_grad and not encoder.packed_trunk._plans
    with torch.no_grad():
        encoder(images)
    assert encoder.packed_trunk._plans
    encoder.train()
    assert not encoder.packed_trunk._plans  # a mode switch drops the plans


def test_weights_changed_in_place_are_repacked():
    encoder = _encoder()
    images = torch.rand(1, 3, 76, 76)
    _packed_features(encoder, images)
    with torch.no_grad():
        encoder.trunk[4][0].conv1.weight.mul_(-1.5)
        encoder.trunk[7][1].bn2.running_var.mul_(3.0)
    torch.testing.assert_close(
        _packed_features(encoder, images), _eager_features(encoder, images), atol=1e-5, rtol=1e-4
    )


def test_reassigned_weights_are_repacked():
    encoder = _encoder()
    images = torch.rand(1, 3, 76, 76)
    _packed_features(encoder, images)
    block = encoder.trunk[6][0]
    block.conv2.weight = nn.Parameter(torch.randn_like(block.conv2.weight) * 0.05)
    block.bn1.running_mean = torch.randn_like(block.bn1.running_mean)
    torch.testing.assert_close(
        _packed_features(encoder, images), _eager_features(encoder, images), atol=1e-5, rtol=1e-4
    )


@pytest.mark.parametrize("assign", [False, True])
def test_loaded_weights_are_repacked(assign):
    encoder, other = _encoder(seed=0), _encoder(seed=1)
    images = torch.rand(1, 3, 76, 76)
    before = _packed_features(encoder, images)
    encoder.load_state_dict(copy.deepcopy(other.state_dict()), assign=assign)
    after = _packed_features(encoder, images)
    assert not torch.allclose(before, after)
    torch.testing.assert_close(after, _eager_features(other, images), atol=1e-5, rtol=1e-4)


def test_copies_and_pickles_start_empty_and_match():
    encoder = _encoder()
    images = torch.rand(1, 3, 76, 76)
    features = _packed_features(encoder, images)
    for clone in (copy.deepcopy(encoder), pickle.loads(pickle.dumps(encoder))):
        assert not clone.packed_trunk._plans
        torch.testing.assert_close(_packed_features(clone, images), features)


def test_plans_per_shape_are_bounded():
    encoder = _encoder()
    for size in range(70, 77):
        _packed_features(encoder, torch.rand(1, 3, size, size))
    assert len(encoder.packed_trunk._plans) == PackedTrunk.max_plans


def test_an_unknown_trunk_layout_is_refused():
    with pytest.raises(ValueError, match="pack_cpu_encoders"):
        PackedTrunk.check_structure(nn.Sequential(nn.Conv2d(3, 8, 3), nn.ReLU()))


def test_a_policy_with_an_ema_packs_the_averages():
    """The EMA swaps parameter storages at every mode switch: the plan must follow."""
    from lerobot.configs.types import FeatureType, PolicyFeature

    from optimus_policy.transformer_gmm.configuration_transformer_gmm import (
        OptimusTransformerGMMConfig,
    )
    from optimus_policy.transformer_gmm.modeling_transformer_gmm import (
        OptimusTransformerGMMPolicy,
    )

    torch.manual_seed(0)
    config = OptimusTransformerGMMConfig(
        preset="30M",
        num_layers=1,
        device="cpu",
        ema_decay=0.5,
        input_features={
            "observation.state": PolicyFeature(FeatureType.STATE, (9,)),
            "observation.images.front": PolicyFeature(FeatureType.VISUAL, (3, 84, 84)),
        },
        output_features={"action": PolicyFeature(FeatureType.ACTION, (7,))},
    )
    policy = OptimusTransformerGMMPolicy(config)
    encoder = policy.transformer.features.encoders["observation_images_front"]
    images = torch.rand(1, 3, 76, 76, generator=torch.Generator().manual_seed(3))
    # The whole policy's actions are a blunt probe here: at initialisation the spatial
    # softmax saturates, so compare the trunk's features, packed and eager.
    for _ in range(2):  # the second round must not act with the first round's plan
        fold_drifted_weights(policy)
        with torch.inference_mode():
            packed = encoder.packed_trunk(encoder.trunk, images)
            eager = encoder.trunk(images)
        torch.testing.assert_close(packed, eager, atol=1e-5, rtol=1e-4)


def test_packing_can_be_turned_off():
    encoder = VisualEncoder((76, 76), pack_for_cpu=False).eval()
    with torch.inference_mode():
        encoder(torch.rand(1, 3, 76, 76))
    assert encoder.packed_trunk is None


@needs_bf16_convolutions
def test_a_bfloat16_plan_is_within_bf16_rounding_of_the_float32_trunk():
    encoder = _encoder()
    encoder.packed_trunk = PackedTrunk(torch.bfloat16)
    images = torch.rand(2, 3, 76, 76, generator=torch.Generator().manual_seed(1))
    with torch.inference_mode():
        packed = encoder.packed_trunk(encoder.trunk, images)
        features = encoder(images)
    eager = encoder.trunk(images).detach()
    assert packed.dtype == torch.float32 and features.dtype == torch.float32
    # bf16 keeps 8 bits of mantissa (a relative step of 2**-8, 0.4%); 17 layers of
    # rounding leave the features about 1% off, and not exactly equal (bf16 really ran).
    assert 1e-4 < relative_rms(packed, eager) < 0.03
    assert 1e-4 < relative_rms(features, _eager_features(encoder, images)) < 0.03


@needs_bf16_convolutions
def test_copies_and_pickles_keep_the_precision():
    encoder = VisualEncoder((76, 76), pack_dtype=torch.bfloat16).eval()
    images = torch.rand(1, 3, 76, 76)
    features = _packed_features(encoder, images)
    for clone in (copy.deepcopy(encoder), pickle.loads(pickle.dumps(encoder))):
        assert clone.packed_trunk.dtype == torch.bfloat16 and not clone.packed_trunk._plans
        torch.testing.assert_close(_packed_features(clone, images), features)
        (plan,) = clone.packed_trunk._plans.values()
        assert plan.stem.weight.dtype == torch.bfloat16


def test_other_precisions_are_refused(monkeypatch):
    with pytest.raises(ValueError, match="float32 or bfloat16"):
        PackedTrunk(torch.float16)
    with pytest.raises(ValueError, match="cpu_encoder_dtype"):
        VisualEncoder((76, 76), pack_for_cpu=False, pack_dtype=torch.bfloat16)
    # A PyTorch without oneDNN has no packed plan to run in bf16: refused, not run in float32.
    monkeypatch.setattr("optimus_policy.common.vision.packing_supported", lambda: False)
    with pytest.raises(ValueError, match="oneDNN"):
        VisualEncoder((76, 76), pack_dtype=torch.bfloat16)
    assert VisualEncoder((76, 76)).packed_trunk is None  # float32 falls back to eager


@needs_bf16_convolutions
def test_the_policy_config_sets_the_trunks_precision():
    from .conftest import make_policy

    policy = make_policy(cpu_encoder_dtype="bfloat16")
    encoders = policy.transformer.features.encoders.values()
    assert [e.packed_trunk.dtype for e in encoders] == [torch.bfloat16] * 2


def test_the_policy_config_refuses_invalid_trunk_precisions():
    from .conftest import make_policy

    with pytest.raises(ValueError, match="float32 or bfloat16"):
        make_policy(cpu_encoder_dtype="float16")
    with pytest.raises(ValueError, match="pack_cpu_encoders"):
        make_policy(cpu_encoder_dtype="bfloat16", pack_cpu_encoders=False)


def _without_bf16_convolutions(monkeypatch) -> None:
    monkeypatch.setattr(
        "optimus_policy.common.cpu_features.bf16_convolutions_supported", lambda: False
    )


def test_a_cpu_without_bf16_convolutions_refuses_a_bf16_trunk_when_it_is_made(monkeypatch):
    """Not at its first call, deep in a rollout, with oneDNN's RuntimeError."""
    _without_bf16_convolutions(monkeypatch)
    with pytest.raises(UnsupportedCPUFeatureError, match=r"AVX-512.*cpu_encoder_dtype at float32"):
        PackedTrunk(torch.bfloat16)
    with pytest.raises(UnsupportedCPUFeatureError, match="--cpu-encoder-dtype float32"):
        VisualEncoder((76, 76), pack_dtype=torch.bfloat16)
    assert PackedTrunk(torch.float32).dtype == torch.float32  # float32 is unaffected


def test_an_eval_override_to_a_bf16_trunk_is_refused_up_front(monkeypatch):
    from optimus_policy.acting import ActingOverrides

    from .conftest import make_policy

    _without_bf16_convolutions(monkeypatch)
    config = make_policy().config
    with pytest.raises(UnsupportedCPUFeatureError, match="--cpu-encoder-dtype bfloat16"):
        ActingOverrides(cpu_encoder_dtype="bfloat16").apply(config, Path("checkpoint"))
    assert config.cpu_encoder_dtype == "float32"


@pytest.mark.skipif(bf16_convolutions_supported(), reason="this CPU packs bf16 convolutions")
def test_this_cpu_refuses_the_bf16_trunk_unpatched():
    """On an AVX2-only CPU the real detector, not a patched one, says no."""
    with pytest.raises(UnsupportedCPUFeatureError):
        PackedTrunk(torch.bfloat16)
