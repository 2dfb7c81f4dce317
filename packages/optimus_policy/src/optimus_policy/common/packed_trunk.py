"""A CPU inference plan for the ResNet-18 camera trunk: BatchNorm folded, weights pre-packed.

At batch size one, PyTorch's eager convolution is slow on a CPU for two reasons. For the
small feature maps of a 76x76 crop (layers 3 and 4 are 5x5 and 3x3), its dispatch
heuristic picks the im2col fallback (``_slow_conv2d_forward``) over oneDNN; and where it
does pick oneDNN, it reorders the weights into oneDNN's blocked layout on every call.
This plan does, once per set of weights, what Inductor's weight freezing does at compile
time, in eager mode: fold each BatchNorm into its convolution
(:func:`torch.nn.utils.fusion.fuse_conv_bn_weights`), pre-pack the folded weights for
the input shape (``mkldnn::_reorder_convolution_weight``), and run every convolution
through oneDNN with its ReLU, and each block's residual add, fused
(``mkldnn::_convolution_pointwise``). It runs a camera faster than the channels_last
eager trunk; ``benchmarks/policy_latency.py`` measures the whole policy both ways.

PyTorch has no public eager API for pre-packed oneDNN convolutions (TorchScript's
``optimize_for_inference`` is deprecated, and no faster), so this uses the
``torch.ops.mkldnn`` operators that Inductor itself emits; :func:`packing_supported`
says whether this build has them. A float32 plan's outputs match the eager trunk's to
float32 rounding.

The plan is only for acting: :class:`~optimus_policy.common.vision.VisualEncoder` uses
it in eval mode with gradients off, and falls back to the eager trunk otherwise. Weights
are never used stale: any change to a source tensor (reassigned, moved to new storage
by ``.to()`` or an EMA swap, or written in place, which bumps its version counter)
re-packs before the next call (:mod:`optimus_policy.common.inference_plan`), and the
encoder also drops the plans on every mode switch and state-dict load.

A plan may also run in bfloat16 (``PackedTrunk(torch.bfloat16)``, the policies'
``cpu_encoder_dtype``): the folded weights are packed in bf16, the image is cast on the
way in and the features back to float32 on the way out, and oneDNN accumulates in
float32. Where the CPU multiplies bf16 natively (AVX-512-BF16 or AMX; common/cpu_features)
that halves the weights' memory traffic and runs the products on bf16 dot-product
instructions; the features then differ slightly from float32's
(``benchmarks/policy_latency.py`` reports the relative RMS), which is why it is opt-in.
oneDNN packs bf16 convolution weights only on CPUs with AVX-512 or AVX-NE-CONVERT;
elsewhere a bf16 plan is refused when it is made
(:func:`~optimus_policy.common.cpu_features.require_bf16_convolutions`), not at its
first call.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn
from torch.nn.utils.fusion import fuse_conv_bn_weights
from torchvision.models.resnet import BasicBlock

from optimus_policy.common.cpu_features import require_bf16_convolutions
from optimus_policy.common.inference_plan import PlanCache
from optimus_policy.errors import ConfigError


def packing_supported() -> bool:
    """Whether this PyTorch build has the oneDNN operators the plan runs on."""
    if not torch.backends.mkldnn.is_available():
        return False
    try:
        torch.ops.mkldnn._convolution_pointwise_.binary  # noqa: B018
        torch.ops.mkldnn._reorder_convolution_weight  # noqa: B018
    except (AttributeError, RuntimeError):
        return False
    return True


@dataclass(frozen=True)
class _PackedConv:
    """One convolution with its BatchNorm folded in and its weight in oneDNN's layout."""

    weight: torch.Tensor
    bias: torch.Tensor
    padding: tuple[int, ...]
    stride: tuple[int, ...]
    dilation: tuple[int, ...]
    groups: int

    @classmethod
    def fold(
        cls, conv: nn.Conv2d, norm: nn.BatchNorm2d, input_shape: torch.Size, dtype: torch.dtype
    ) -> _PackedConv:
        weight, bias = fuse_conv_bn_weights(
            conv.weight,
            conv.bias,
            norm.running_mean,
            norm.running_var,
            norm.eps,
            norm.weight,
            norm.bias,
        )
        geometry = (tuple(conv.padding), tuple(conv.stride), tuple(conv.dilation), conv.groups)
        # Folded in float32, then rounded once: folding in bf16 would round twice.
        packed = torch.ops.mkldnn._reorder_convolution_weight(
            weight.detach().to(dtype), *geometry, list(input_shape)
        )
        return cls(packed, bias.detach().to(dtype), *geometry)

    def __call__(self, x: torch.Tensor, activation: str) -> torch.Tensor:
        return torch.ops.mkldnn._convolution_pointwise(
            x, self.weight, self.bias, *self._geometry(), activation, [], ""
        )

    def add_relu_(self, x: torch.Tensor, residual: torch.Tensor) -> torch.Tensor:
        """``relu(conv(x) + residual)`` in one oneDNN call, written into ``residual``.

        In place because the out-of-place form first copies ``residual``, once per block;
        every residual here is an intermediate of the plan, dead afterwards.
        """
        return torch.ops.mkldnn._convolution_pointwise_.binary(
            residual, x, self.weight, self.bias, *self._geometry(), "add", 1.0, "relu", [], ""
        )

    def _geometry(self) -> tuple:
        return self.padding, self.stride, self.dilation, self.groups


@dataclass(frozen=True)
class _PackedBlock:
    """A ResNet BasicBlock: ``relu(bn2(conv2(relu(bn1(conv1(x))))) + shortcut(x))``."""

    first: _PackedConv
    second: _PackedConv
    shortcut: _PackedConv | None

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        residual = x if self.shortcut is None else self.shortcut(x, "none")
        return self.second.add_relu_(self.first(x, "relu"), residual)


class _Plan:
    """The packed trunk for one input shape and precision."""

    def __init__(self, trunk: nn.Sequential, input_shape: torch.Size, dtype: torch.dtype) -> None:
        stem, stem_norm, _, pool, *stages = trunk
        self.dtype = dtype
        with torch.no_grad():
            self.stem = _PackedConv.fold(stem, stem_norm, input_shape, dtype)
            self.pool = pool
            shape = pool(stem(torch.zeros(input_shape))).shape
            self.blocks: list[_PackedBlock] = []
            for stage in stages:
                for block in stage:
                    shortcut = None
                    if block.downsample is not None:
                        conv, norm = block.downsample
                        shortcut = _PackedConv.fold(conv, norm, shape, dtype)
                    first = _PackedConv.fold(block.conv1, block.bn1, shape, dtype)
                    middle = block.conv1(torch.zeros(shape)).shape
                    second = _PackedConv.fold(block.conv2, block.bn2, middle, dtype)
                    self.blocks.append(_PackedBlock(first, second, shortcut))
                    shape = block.conv2(torch.zeros(middle)).shape

    def __call__(self, images: torch.Tensor) -> torch.Tensor:
        x = self.pool(self.stem(images.to(self.dtype), "relu"))
        for block in self.blocks:
            x = block(x)
        return x.float()


class PackedTrunk(PlanCache[_Plan]):
    """Runs a torchvision ResNet trunk (stem, max-pool, BasicBlock stages) packed.

    ``trunk`` is passed at every call; plans are built per input shape on first use and
    dropped when any source tensor changes or :meth:`clear` is called
    (:class:`~optimus_policy.common.inference_plan.PlanCache`). Copies and pickles start
    empty (packed oneDNN tensors have no storage to copy) and keep the precision.
    A bfloat16 trunk raises
    :class:`~optimus_policy.common.cpu_features.UnsupportedCPUFeatureError` on a CPU whose
    oneDNN cannot pack bf16 convolutions.
    """

    def __init__(self, dtype: torch.dtype = torch.float32) -> None:
        super().__init__(dtype)
        if dtype == torch.bfloat16:
            require_bf16_convolutions(
                "A bfloat16 packed camera trunk (cpu_encoder_dtype=bfloat16)",
                "Act in float32: leave cpu_encoder_dtype at float32, or pass optimus-eval "
                "--cpu-encoder-dtype float32 for a checkpoint saved with bfloat16.",
            )

    @staticmethod
    def check_structure(trunk: nn.Sequential) -> None:
        """Raise if ``trunk`` is not the torchvision ResNet layout the plan folds."""
        layers = list(trunk)
        expected = (nn.Conv2d, nn.BatchNorm2d, nn.ReLU, nn.MaxPool2d)
        stem = layers[:4]
        ok = len(layers) > 4 and all(map(isinstance, stem, expected))
        for stage in layers[4:]:
            ok = ok and isinstance(stage, nn.Sequential)
            for block in stage if ok else ():
                ok = ok and isinstance(block, BasicBlock)
                if ok and block.downsample is not None:
                    ok = [type(m) for m in block.downsample] == [nn.Conv2d, nn.BatchNorm2d]
        if not ok:
            raise ConfigError(
                "PackedTrunk folds torchvision's ResNet-18/34 trunk (conv, bn, relu, maxpool, "
                "BasicBlock stages); this trunk differs. Turn off config.pack_cpu_encoders."
            )

    def __call__(self, trunk: nn.Sequential, images: torch.Tensor) -> torch.Tensor:
        plan = self.plan(trunk, images.shape, lambda: _Plan(trunk, images.shape, self.dtype))
        return plan(images.contiguous())
