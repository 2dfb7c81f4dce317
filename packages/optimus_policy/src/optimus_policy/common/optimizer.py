"""LeRobot's AdamW with PyTorch's fused kernel: the same update, faster on CPU.

LeRobot's ``adamw`` builds ``torch.optim.AdamW`` with PyTorch's default implementation,
which on CPU is a Python loop over the parameter tensors (85 for the ``lowdim``
Transformer-GMM), a sizeable share of a small model's training step; the fused kernel
does the same update in one pass. Registered as ``--optimizer.type=optimus_adamw``;
``fused=False`` gives LeRobot's behaviour back.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from lerobot.optim import AdamWConfig
from lerobot.optim.optimizers import OptimizerConfig, OptimizerParams


@OptimizerConfig.register_subclass("optimus_adamw")
@dataclass
class FusedAdamWConfig(AdamWConfig):
    fused: bool = True

    def build(self, params: OptimizerParams) -> torch.optim.Optimizer:
        kwargs = asdict(self)
        kwargs.pop("grad_clip_norm")
        return torch.optim.AdamW(params, **kwargs)
