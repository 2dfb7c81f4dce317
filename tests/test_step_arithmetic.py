"""benchmarks/step_arithmetic.py: the arithmetic of one cached action, counted by torch."""

import importlib.util
import sys
from pathlib import Path

import pytest
from lerobot.configs.types import FeatureType, PolicyFeature

from optimus_policy.transformer_gmm.configuration_transformer_gmm import (
    OptimusTransformerGMMConfig,
)
from optimus_policy.transformer_gmm.modeling_transformer_gmm import OptimusTransformerGMMPolicy

BENCHMARKS = Path(__file__).parents[1] / "benchmarks"
_spec = importlib.util.spec_from_file_location("step_arithmetic", BENCHMARKS / "step_arithmetic.py")
step_arithmetic = importlib.util.module_from_spec(_spec)
sys.modules["step_arithmetic"] = step_arithmetic  # dataclasses look their module up there
_spec.loader.exec_module(step_arithmetic)


def resnet18_conv_flop(size: int) -> int:
    """ResNet-18's convolutions up to layer 4 on a ``size`` x ``size`` RGB image, 2 FLOP
    per multiply-add, worked out by hand from the architecture."""
    side = (size + 6 - 7) // 2 + 1  # conv1: 7x7, stride 2, padding 3
    flop = 2 * 49 * 3 * 64 * side**2
    side = (side + 2 - 3) // 2 + 1  # max-pool: 3x3, stride 2, padding 1
    flop += 4 * 2 * 9 * 64 * 64 * side**2  # layer 1: four 3x3 convolutions
    width = 64
    # Layers 2-4: a strided 3x3 convolution, three more 3x3 ones and a 1x1 shortcut.
    for out in (128, 256, 512):
        side = (side + 2 - 3) // 2 + 1
        flop += 2 * 9 * width * out * side**2 + 3 * 2 * 9 * out * out * side**2
        flop += 2 * width * out * side**2
        width = out
    return flop


def eager_policy(preset: str, **overrides) -> OptimusTransformerGMMPolicy:
    features = {
        "observation.state": PolicyFeature(FeatureType.STATE, (9,)),
        "observation.environment_state": PolicyFeature(FeatureType.ENV, (14,)),
    }
    if preset != "lowdim":
        for name in ("front", "wrist"):
            features[f"observation.images.{name}"] = PolicyFeature(FeatureType.VISUAL, (3, 84, 84))
    settings = {"pack_cpu_encoders": False, "pack_cpu_transformer": False} | overrides
    config = OptimusTransformerGMMConfig(
        preset=preset,
        device="cpu",
        input_features=features,
        output_features={"action": PolicyFeature(FeatureType.ACTION, (7,))},
        **settings,
    )
    return OptimusTransformerGMMPolicy(config).eval()


@pytest.fixture(scope="module")
def cached_30m():
    return step_arithmetic.count_step_arithmetic(eager_policy("30M"))


def test_the_trunk_count_is_two_resnet18s_on_the_evaluation_crop(cached_30m):
    counted = cached_30m
    assert counted.cached
    assert counted.trunk_gflop * 1e9 == pytest.approx(2 * resnet18_conv_flop(76), rel=1e-9)
    # The action adds the keypoint projections, the transformer and the head to the trunks.
    assert counted.trunk_gflop < counted.gflop < 1.2 * counted.trunk_gflop
    assert counted.gflops_at(1e3) == pytest.approx(counted.gflop)


def test_the_naive_path_encodes_the_whole_window(cached_30m):
    cached = cached_30m
    naive = step_arithmetic.count_step_arithmetic(eager_policy("30M", cache_rollout_tokens=False))
    assert not naive.cached
    assert naive.trunk_gflop == pytest.approx(step_arithmetic.CONTEXT * cached.trunk_gflop)
    assert (
        naive.trunk_gflop
        < naive.gflop
        < naive.trunk_gflop + 2 * (cached.gflop - cached.trunk_gflop)
    )


def test_lowdim_has_no_trunk_and_a_bigger_transformer_costs_more(cached_30m):
    lowdim = step_arithmetic.count_step_arithmetic(eager_policy("lowdim"))
    small = cached_30m
    large = step_arithmetic.count_step_arithmetic(eager_policy("100M"))
    assert lowdim.trunk_gflop == 0 and lowdim.gflop > 0
    assert large.trunk_gflop == pytest.approx(small.trunk_gflop)
    assert large.gflop - large.trunk_gflop > 4 * (small.gflop - small.trunk_gflop)


@pytest.mark.parametrize("packed", ["pack_cpu_transformer", "pack_cpu_encoders"])
def test_packed_plans_which_the_counter_cannot_see_are_refused(packed):
    with pytest.raises(ValueError, match="eager path"):
        step_arithmetic.count_step_arithmetic(eager_policy("lowdim", **{packed: True}))
