"""What this CPU can do: ``--dtype auto``'s training precision, and which bf16 plans run.

Two questions with different answers on today's x86 CPUs:

- *Fast* bf16 (:func:`native_bf16_supported`): AVX-512-BF16 or AMX-BF16 multiply bf16
  natively. Elsewhere oneDNN emulates the products with conversions, which gains little
  or loses, so ``--dtype auto`` trains in float32 there.
- *Possible* bf16 for pre-packed oneDNN convolutions (:func:`bf16_convolutions_supported`):
  oneDNN's bf16 weight reorder needs AVX-512 (BW, VL and DQ) or AVX-NE-CONVERT. On an
  AVX2-only CPU (an AMD EPYC of this project's CI pool) it raises ``RuntimeError:
  mkldnn_reorder_conv2d_weight: bf16 path needs the cpu support ...`` at the first call,
  so the bf16 camera trunk (:class:`~optimus_policy.common.packed_trunk.PackedTrunk`)
  refuses up front with :class:`UnsupportedCPUFeatureError` instead. Eager bf16
  (autocast training, the packed transformer's ``F.linear``) runs on such CPUs, emulated.
"""

from __future__ import annotations

import torch

from optimus_policy.errors import UnsupportedCPUFeatureError

__all__ = [
    "UnsupportedCPUFeatureError",
    "bf16_convolutions_supported",
    "cpu_name",
    "native_bf16_supported",
    "require_bf16_convolutions",
]


def cpu_name() -> str:
    """The CPU model as PyTorch reads it (``AMD EPYC``, ``Intel(R) Xeon(R) ...``)."""
    return str(torch.cpu.get_capabilities().get("cpu_name", "unknown CPU"))


def native_bf16_supported() -> bool:
    """Whether this CPU multiplies bfloat16 natively (AVX-512-BF16 or AMX-BF16).

    Elsewhere oneDNN emulates bf16 products with conversions, which gains little or loses.
    """
    capabilities = torch.cpu.get_capabilities()
    return bool(capabilities.get("avx512_bf16") or capabilities.get("amx_bf16"))


def bf16_convolutions_supported() -> bool:
    """Whether oneDNN can pre-pack and run bf16 convolutions on this CPU.

    This is oneDNN's own test (AVX-512 BW+VL+DQ, or AVX-NE-CONVERT), as PyTorch exposes
    it; a build without oneDNN answers False.
    """
    if not torch.backends.mkldnn.is_available():
        return False
    try:
        return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return False


def require_bf16_convolutions(what: str, fix: str) -> None:
    """Raise :class:`UnsupportedCPUFeatureError` naming ``what`` and ``fix`` unless
    :func:`bf16_convolutions_supported`."""
    if not bf16_convolutions_supported():
        raise UnsupportedCPUFeatureError(
            f"{what} needs oneDNN's bf16 convolutions, which need AVX-512 (BW, VL, DQ) or "
            f"AVX-NE-CONVERT; this CPU ({cpu_name()}) has neither. {fix}"
        )
