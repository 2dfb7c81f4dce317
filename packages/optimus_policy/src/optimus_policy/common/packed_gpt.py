"""A CPU inference plan for the GPT at rollouts: the newest position only, linears pre-packed.

A rollout step needs the transformer's output at the newest position only. In a causal
stack that output reads every position's keys and values at every layer, so all layers
but the last run in full; the last layer runs its query, output projection and MLP on
the newest position alone, which skips 11% of a 6-layer stack's products.

At batch size one the products are small (8 rows by 256 columns), and PyTorch's eager
``F.linear`` re-packs the weight matrix into the GEMM kernel's layout inside every call.
On one CPU thread the plan instead packs each multi-row product's weight once, for its
row count, into MKL's layout (``mkl::_mkl_reorder_linear_weight``) and multiplies with
``mkl::_mkl_linear``: what Inductor's weight freezing emits for a float32 linear with a
static batch, without the compile. That pays for the multi-row products on one thread
(weights streamed from memory, as in a rollout), but not on two threads, and not reliably
for the one-row products of the last layer. So single-row products, and every product on
more threads, stay eager; the plan is keyed by the thread count. PyTorch has no public
eager API for the packed operators; :func:`mkl_packing_supported` says whether this build
has them. Outputs match the eager stack to float32 rounding.

With ``dtype=torch.bfloat16`` (the config's ``cpu_transformer_dtype``) every product runs
on weights rounded to bf16 once, as CPU autocast runs them in training: linears and
attention in bf16, LayerNorms and the residual stream in float32. MKL's packed operators
are float32-only, so these products go through ``F.linear`` (oneDNN). A rollout streams
every weight of the stack once per step, and at 8 rows the products are bound by that
traffic, which bf16 weights halve: on a CPU with native bf16 products (AVX-512-BF16) they
run faster than packed float32 ones.

The plan is only for acting (:func:`~optimus_policy.common.inference_plan.plan_applies`);
:class:`PackedGPT` rebuilds it whenever a weight changes. ``benchmarks/policy_latency.py``
times rollouts with and without it.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
import torch.nn.functional as F
from torch import nn

from optimus_policy.common.gpt import GPT, Block
from optimus_policy.common.inference_plan import PlanCache

LinearFn = Callable[[torch.Tensor], torch.Tensor]


def mkl_packing_supported() -> bool:
    """Whether this PyTorch build has the MKL pre-packed linear operators."""
    if not torch.backends.mkl.is_available():
        return False
    try:
        torch.ops.mkl._mkl_linear  # noqa: B018
        torch.ops.mkl._mkl_reorder_linear_weight  # noqa: B018
    except (AttributeError, RuntimeError):
        return False
    return True


def _packed_linear(linear: nn.Linear, rows: int, pack: bool, dtype: torch.dtype) -> LinearFn:
    """``linear`` for ``(rows, in)`` inputs; with ``pack``, multi-row float32 products run
    on a weight pre-packed for that row count. A ``dtype`` other than float32 rounds the
    weights to it and returns its outputs in it, as autocast does."""
    weight = linear.weight.detach()
    bias = None if linear.bias is None else linear.bias.detach()
    if dtype != torch.float32:
        weight = weight.to(dtype)
        bias = None if bias is None else bias.to(dtype)
        return lambda x: F.linear(x.to(dtype), weight, bias)
    if not pack or rows == 1:
        return lambda x: F.linear(x, weight, bias)
    packed = torch.ops.mkl._mkl_reorder_linear_weight(weight, rows)
    return lambda x: torch.ops.mkl._mkl_linear(x, packed, weight, bias, rows)


def _layer_norm(norm: nn.LayerNorm, x: torch.Tensor) -> torch.Tensor:
    return F.layer_norm(x, norm.normalized_shape, norm.weight, norm.bias, norm.eps)


class _BlockPlan:
    """One pre-LN block on ``(B, T, D)`` tokens; the last block returns position T only."""

    def __init__(
        self, block: Block, batch: int, length: int, last: bool, pack: bool, dtype: torch.dtype
    ) -> None:
        self.block = block
        self.heads = block.attention.heads
        self.last = last
        rows = batch if last else batch * length
        self.qkv = _packed_linear(block.attention.qkv, batch * length, pack, dtype)
        self.out = _packed_linear(block.attention.out, rows, pack, dtype)
        self.expand = _packed_linear(block.mlp[0], rows, pack, dtype)
        self.contract = _packed_linear(block.mlp[2], rows, pack, dtype)

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        batch, length, dim = x.shape
        block = self.block
        h = _layer_norm(block.norm_attention, x).reshape(batch * length, dim)
        qkv = self.qkv(h).view(batch, length, 3, self.heads, dim // self.heads)
        q, k, v = (part.transpose(1, 2) for part in qkv.unbind(2))  # (B, heads, T, d)
        if self.last:
            # The newest query sees every position: no mask.
            y = F.scaled_dot_product_attention(q[:, :, -1:], k, v)
            x = x[:, -1]
        else:
            y = F.scaled_dot_product_attention(q, k, v, is_causal=True)
            x = x.reshape(batch * length, dim)
        # In bf16 the products' outputs are bf16 and these sums promote back to float32.
        x = x + self.out(y.transpose(1, 2).reshape(x.shape))
        x = x + self.contract(F.gelu(self.expand(_layer_norm(block.norm_mlp, x))))
        return x if self.last else x.view(batch, length, dim)


class _GPTPlan:
    def __init__(self, gpt: GPT, batch: int, length: int, pack: bool, dtype: torch.dtype) -> None:
        count = len(gpt.blocks)
        self.blocks = [
            _BlockPlan(block, batch, length, i == count - 1, pack, dtype)
            for i, block in enumerate(gpt.blocks)
        ]
        self.norm = gpt.norm

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        for block in self.blocks:
            x = block(x)
        return _layer_norm(self.norm, x)


class PackedGPT(PlanCache[_GPTPlan]):
    """``gpt(x)[:, -1]`` for ``(B, T, D)`` tokens, through a plan per ``(B, T)`` and
    CPU thread count. ``pack`` = False keeps every float32 product eager (for
    comparisons); ``dtype`` is the products' precision (float32 or bfloat16)."""

    def __init__(self, dtype: torch.dtype = torch.float32) -> None:
        super().__init__(dtype)
        self.pack = mkl_packing_supported()

    def __call__(self, gpt: GPT, x: torch.Tensor) -> torch.Tensor:
        batch, length, _ = x.shape
        threads = torch.get_num_threads()
        pack = self.pack and threads == 1
        plan = self.plan(
            gpt, (batch, length, threads), lambda: _GPTPlan(gpt, batch, length, pack, self.dtype)
        )
        return plan(x.contiguous())
