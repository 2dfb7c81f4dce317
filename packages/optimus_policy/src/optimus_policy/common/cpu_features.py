"""What this CPU can do fast: ``--dtype auto``'s training precision, and acting in bf16."""

from __future__ import annotations

import torch


def native_bf16_supported() -> bool:
    """Whether this CPU multiplies bfloat16 natively (AVX-512-BF16 or AMX-BF16).

    Elsewhere oneDNN emulates bf16 products with conversions, which gains little or loses.
    """
    capabilities = torch.cpu.get_capabilities()
    return bool(capabilities.get("avx512_bf16") or capabilities.get("amx_bf16"))
