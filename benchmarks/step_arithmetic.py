"""How much arithmetic one cached policy action does, and the latency floor it sets.

A latency target is only reachable where the host can do the step's arithmetic in that
time. At batch one a camera preset's step is mostly the two ResNet-18 trunks encoding the
new frame (76x76 crops), so its floating-point operations, set against the host's cached
matrix-product rate (``host_speed.py``'s sgemm), give the fastest the step could be, and
a measured time gives the fraction of that rate the step reached.

The count is torch's own (``torch.utils.flop_counter.FlopCounterMode``), on the eager
float32 path: the packed plans (``common/packed_trunk``, ``common/packed_gpt``) call oneDNN
and MKL kernels that the counter does not see. They do the same trunk arithmetic; the
packed transformer skips all but the newest position in its last layer, about 1% of the
``30M`` step, so the eager count is a slight over-estimate for it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch.utils.flop_counter import FlopCounterMode

CONTEXT = 8  # frames in the window; the count is taken once the window is full


@dataclass(frozen=True)
class StepArithmetic:
    """Floating-point operations of one cached ``select_action`` of one preset."""

    preset: str
    gflop: float  # the whole action: new-frame encoding, transformer, GMM head
    trunk_gflop: float  # the camera trunks' share (0 for ``lowdim``)

    def floor_ms(self, gflops: float) -> float:
        """The action's time if every operation ran at ``gflops``."""
        return 1e3 * self.gflop / gflops

    def as_dict(self) -> dict:
        return asdict(self)


def count_step_arithmetic(policy) -> StepArithmetic:
    """Count one steady-state cached action of an eager Transformer-GMM ``policy``.

    ``policy`` must run the eager paths (``pack_cpu_encoders`` and ``pack_cpu_transformer``
    off) and cache its tokens, or the counter misses the packed kernels' work or counts
    the naive path's re-encoding.
    """
    config = policy.config
    if config.pack_cpu_encoders or config.pack_cpu_transformer or not config.cache_rollout_tokens:
        raise ValueError(
            "count_step_arithmetic needs the eager cached path: build the policy with "
            "pack_cpu_encoders=False, pack_cpu_transformer=False, cache_rollout_tokens=True."
        )
    generator = torch.Generator().manual_seed(0)
    frames = [
        {k: torch.rand(1, *f.shape, generator=generator) for k, f in config.input_features.items()}
        for _ in range(CONTEXT + 1)
    ]
    policy.reset()
    for frame in frames[:CONTEXT]:
        policy.select_action(frame)
    with FlopCounterMode(display=False) as step:
        policy.select_action(frames[CONTEXT])
    trunk_flop = 0
    features = policy.transformer.features
    with torch.inference_mode():
        for key in config.camera_keys:
            channels, *full_size = config.input_features[key].shape
            size = (config.crop_size,) * 2 if config.crop_size else full_size
            crop = torch.rand(1, channels, *size, generator=generator)
            encoder = features.encoders[key.replace(".", "_")]
            with FlopCounterMode(display=False) as trunk:
                encoder.trunk(crop)
            trunk_flop += trunk.get_total_flops()
    return StepArithmetic(config.preset, step.get_total_flops() / 1e9, trunk_flop / 1e9)
