"""How much arithmetic one policy action does, and so the rate a latency asks of the host.

A latency is an arithmetic rate in disguise: at batch one a camera preset's cached action
is mostly the two ResNet-18 trunks encoding the new frame (76x76 crops), so its
floating-point operations divided by the time give the rate the step ran at, and divided
by a target time the rate the target asks for. Set beside the host's matrix-product rate
(``host_speed.py``) and the naive path's (the same trunks on the whole window at once,
where the kernels run best), that says whether a target needs a faster kernel or a faster
machine.

The count is torch's own (``torch.utils.flop_counter.FlopCounterMode``), on the eager
float32 path: the packed plans (``common/packed_trunk``, ``common/packed_gpt``) call oneDNN
and MKL kernels that the counter does not see. They do the same trunk arithmetic; the
packed transformer skips all but the newest position in its last layer, about 1% of the
``30M`` cached action, so the eager count slightly over-states that one.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch.utils.flop_counter import FlopCounterMode

CONTEXT = 8  # frames in the window; the count is taken once the window is full


@dataclass(frozen=True)
class StepArithmetic:
    """Floating-point operations of one steady-state ``select_action`` of one preset."""

    preset: str
    cached: bool  # encodes the new frame only (cache_rollout_tokens), or the whole window
    gflop: float  # the whole action: encoding, transformer, GMM head
    trunk_gflop: float  # the camera trunks' share (0 for ``lowdim``)

    def gflops_at(self, ms: float) -> float:
        """The rate, in GFLOPS, of acting in ``ms`` milliseconds."""
        return self.gflop / ms * 1e3

    def as_dict(self) -> dict:
        return asdict(self)


def count_step_arithmetic(policy) -> StepArithmetic:
    """Count one steady-state action of an eager Transformer-GMM ``policy``.

    ``policy`` must run the eager paths (``pack_cpu_encoders`` and ``pack_cpu_transformer``
    off), or the counter misses the packed kernels' work.
    """
    config = policy.config
    if config.pack_cpu_encoders or config.pack_cpu_transformer:
        raise ValueError(
            "count_step_arithmetic needs the eager path, whose operations torch can count: "
            "build the policy with pack_cpu_encoders=False and pack_cpu_transformer=False."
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
            with FlopCounterMode(display=False) as trunk:
                features.encoders[key.replace(".", "_")].trunk(crop)
            trunk_flop += trunk.get_total_flops()
    frames_encoded = 1 if config.cache_rollout_tokens else CONTEXT
    return StepArithmetic(
        config.preset,
        config.cache_rollout_tokens,
        step.get_total_flops() / 1e9,
        frames_encoded * trunk_flop / 1e9,
    )
