"""The paper's learning-rate schedule as a LeRobot scheduler: linear decay, then constant.

OPTIMUS decays the learning rate linearly from 1e-4 to 1e-5 over 100K steps and keeps it
there, with no warm-up. Registered as ``--scheduler.type=optimus_linear_decay``.
"""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.optim.schedulers import LRSchedulerConfig
from torch.optim import Optimizer
from torch.optim.lr_scheduler import LambdaLR


@LRSchedulerConfig.register_subclass("optimus_linear_decay")
@dataclass
class LinearDecaySchedulerConfig(LRSchedulerConfig):
    num_warmup_steps: int | None = 0
    decay_steps: int = 100_000
    final_ratio: float = 0.1  # 1e-4 -> 1e-5

    def build(self, optimizer: Optimizer, num_training_steps: int) -> LambdaLR:
        def factor(step: int) -> float:
            progress = min(step, self.decay_steps) / max(1, self.decay_steps)
            return 1.0 - (1.0 - self.final_ratio) * progress

        return LambdaLR(optimizer, factor)
