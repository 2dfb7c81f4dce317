"""The CPU inference plan of the transformer (common/packed_gpt).

Its newest-position output must equal the eager stack's (in bf16: the eager stack's under
CPU autocast, as it trains), it must run only where it is valid (eval, no gradients), and
it must never act with stale weights.
"""

from __future__ import annotations

import copy
import pickle

import pytest
import torch
from torch import nn

from optimus_policy.common.gpt import GPT
from optimus_policy.common.packed_gpt import PackedGPT, mkl_packing_supported

from .conftest import (
    assert_same_rollout,
    fold_drifted_weights,
    lowdim_rollout_policy,
    relative_rms,
)

PACKINGS = [
    pytest.param(True, marks=pytest.mark.skipif(not mkl_packing_supported(), reason="no MKL")),
    False,
]


def _gpt(dim: int = 64, layers: int = 3, heads: int = 4, seed: int = 0) -> GPT:
    """A GPT whose weights are large enough for attention to be far from uniform."""
    torch.manual_seed(seed)
    gpt = GPT(dim, layers, heads)
    with torch.no_grad():
        for parameter in gpt.parameters():
            parameter.normal_(0.0, 0.2 if parameter.dim() > 1 else 0.1)
    return gpt.eval()


def _eager_last(gpt: GPT, x: torch.Tensor) -> torch.Tensor:
    with torch.no_grad():
        return gpt(x)[:, -1]


@pytest.mark.parametrize("threads", [1, 2])  # MKL packs the products on one thread only
@pytest.mark.parametrize("pack", PACKINGS)
@pytest.mark.parametrize("shape", [(1, 8, 64), (2, 8, 64), (3, 5, 64), (1, 1, 64)])
def test_the_newest_output_matches_the_eager_stack(shape, pack, threads):
    torch.set_num_threads(threads)
    gpt = _gpt()
    packed = PackedGPT()
    packed.pack = pack
    x = torch.randn(*shape, generator=torch.Generator().manual_seed(1))
    with torch.inference_mode():
        got = packed(gpt, x)
    assert got.shape == (shape[0], shape[2])
    torch.testing.assert_close(got, _eager_last(gpt, x), atol=1e-5, rtol=1e-4)


def test_each_batch_length_and_thread_count_gets_its_own_plan():
    gpt, packed = _gpt(), PackedGPT()
    with torch.inference_mode():
        for shape, threads in [((1, 8, 64), 2), ((1, 3, 64), 2), ((1, 8, 64), 1), ((1, 8, 64), 2)]:
            torch.set_num_threads(threads)
            packed(gpt, torch.randn(*shape))
    assert set(packed._plans) == {(1, 8, 2), (1, 3, 2), (1, 8, 1)}


def test_weights_changed_in_place_reassigned_or_loaded_are_repacked():
    gpt, packed = _gpt(), PackedGPT()
    x = torch.randn(1, 8, 64)
    changes = [
        lambda: gpt.blocks[1].mlp[0].weight.mul_(-1.5),
        lambda: setattr(gpt.blocks[2].attention.qkv, "weight", nn.Parameter(torch.randn(192, 64))),
        lambda: gpt.blocks[0].norm_attention.bias.add_(0.3),
        lambda: gpt.load_state_dict(_gpt(seed=1).state_dict()),
    ]
    for change in changes:
        with torch.inference_mode():
            before = packed(gpt, x)
        with torch.no_grad():
            change()
        with torch.inference_mode():
            after = packed(gpt, x)
        assert not torch.allclose(before, after)
        torch.testing.assert_close(after, _eager_last(gpt, x), atol=1e-5, rtol=1e-4)


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("shape", [(1, 8, 64), (2, 8, 64), (1, 1, 64)])
def test_a_bfloat16_plan_computes_what_autocast_trains(shape, threads):
    """The bf16 plan is the eager stack under CPU bf16 autocast (which the bf16 training
    runs use), on float32 inputs and outputs: not float32's outputs, but near them."""
    torch.set_num_threads(threads)
    gpt = _gpt()
    x = torch.randn(*shape, generator=torch.Generator().manual_seed(1))
    with torch.inference_mode():
        got = PackedGPT(torch.bfloat16)(gpt, x)
        with torch.autocast("cpu", dtype=torch.bfloat16):
            autocast = gpt(x)[:, -1].float()
    assert got.dtype == torch.float32
    torch.testing.assert_close(got, autocast)
    assert 0 < relative_rms(got, _eager_last(gpt, x)) < 0.02


def test_a_plan_runs_in_float32_or_bfloat16_only():
    with pytest.raises(ValueError, match="float32 or bfloat16"):
        PackedGPT(torch.float16)


@pytest.mark.parametrize("dtype", [torch.float32, torch.bfloat16])
def test_copies_and_pickles_start_empty_and_match(dtype):
    gpt, packed = _gpt(), PackedGPT(dtype)
    x = torch.randn(1, 8, 64)
    with torch.inference_mode():
        expected = packed(gpt, x)
    for clone in (copy.deepcopy(packed), pickle.loads(pickle.dumps(packed))):
        assert not clone._plans and clone.dtype == dtype
        with torch.inference_mode():
            torch.testing.assert_close(clone(gpt, x), expected, atol=0, rtol=0)


def test_the_policy_acts_through_the_plan_only_in_eval_without_gradients():
    policy, frame = lowdim_rollout_policy("optimus_transformer_gmm")
    transformer = policy.transformer
    tokens = torch.randn(1, 8, transformer.token.out_features)
    policy.train()
    with torch.no_grad():
        transformer.last_output(tokens)
    assert not transformer.packed_gpt._plans
    policy.eval()
    output = transformer.last_output(tokens)  # gradients on: the eager stack, which has one
    assert output.requires_grad and not transformer.packed_gpt._plans
    policy.select_action(frame)
    assert transformer.packed_gpt._plans
    policy.train()
    assert not transformer.packed_gpt._plans  # a mode switch drops the plans


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("kind", ["optimus_transformer_gmm", "optimus_bet"])
def test_rollouts_with_and_without_the_plan_act_alike(kind, threads):
    torch.set_num_threads(threads)
    policy, frame = lowdim_rollout_policy(kind)
    eager = copy.deepcopy(policy)
    eager.transformer.packed_gpt = None
    generator = torch.Generator().manual_seed(1)
    frames = [
        {k: torch.rand(v.shape, generator=generator) for k, v in frame.items()} for _ in range(10)
    ]
    assert_same_rollout(eager, policy, frames, seed=5, atol=2e-5, rtol=0)
    assert policy.transformer.packed_gpt._plans


def test_a_policy_with_an_ema_acts_with_the_averages():
    """The EMA swaps parameter storages at every mode switch: the plan must follow."""
    policy, _ = lowdim_rollout_policy("optimus_transformer_gmm", ema_decay=0.5)
    transformer = policy.transformer
    tokens = torch.randn(1, 8, transformer.token.out_features)
    for _ in range(2):  # the second round must not act with the first round's plan
        fold_drifted_weights(policy)
        with torch.inference_mode():
            packed = transformer.last_output(tokens)
            eager = transformer.encode(tokens)[:, -1]
        torch.testing.assert_close(packed, eager, atol=1e-5, rtol=1e-4)


def test_the_plan_can_be_turned_off():
    policy, frame = lowdim_rollout_policy("optimus_transformer_gmm", pack_cpu_transformer=False)
    assert policy.transformer.packed_gpt is None
    policy.select_action(frame)


def test_the_config_builds_a_bfloat16_plan_where_there_is_a_transformer():
    policy, frame = lowdim_rollout_policy(
        "optimus_transformer_gmm", cpu_transformer_dtype="bfloat16"
    )
    assert policy.transformer.packed_gpt.dtype == torch.bfloat16
    policy.select_action(frame)
    with pytest.raises(ValueError, match="packed CPU transformer only"):
        lowdim_rollout_policy(
            "optimus_transformer_gmm", cpu_transformer_dtype="bfloat16", pack_cpu_transformer=False
        )
    with pytest.raises(ValueError, match="float32 or bfloat16"):
        lowdim_rollout_policy("optimus_bet", cpu_transformer_dtype="float16")
    for kind in ("optimus_bc_mlp", "optimus_bc_rnn"):
        with pytest.raises(ValueError, match="has no transformer"):
            lowdim_rollout_policy(kind, cpu_transformer_dtype="bfloat16")
