"""An exponential moving average (EMA) of a policy's weights, which the policy acts with.

Why: a Transformer-GMM's rollout success swings widely between checkpoints of one run,
and averaging the last few saved checkpoints removes much of that swing
(``optimus_policy.averaging``). An EMA is the continuous form of that average (Polyak and
Juditsky 1992; diffusion policy and most image generators act with one): after every
optimiser step the average moves towards the new weights by ``1 - decay``, so it covers
the last ``~1 / (1 - decay)`` steps.

Acting with the average can lift a run's success early in training and cost some late
in it; whether it pays depends on where training is, so ``optimus-eval --no-ema`` scores
the training weights of the same checkpoint, and ``optimus-select`` tries both.
``benchmarks/policy_success.py --ema-decay`` measures the two on Stack.

How it fits LeRobot without a custom training loop: ``lerobot-train`` calls
``policy.update()`` after every optimiser step, where the policy folds its weights in.
The averages are buffers of the policy's ``ema`` submodule, so ``model.safetensors``
holds them beside the training weights and a resumed run carries on from both.

Acting with the average: switching the policy to eval mode (``select_action`` does) swaps
each averaged tensor with its parameter's data, a pointer swap rather than a copy, and
train mode swaps them back. Every rollout path (cached, naive, compiled) then uses the
average without knowing about it, and the optimiser only ever sees training weights.
Only parameters are averaged; buffers (BatchNorm's running statistics, which are moving
averages already, and constants) stay as they are.

The decay warms up as ``min(decay, (1 + n) / (10 + n))`` after ``n`` updates, so the
random initialisation is forgotten within the first few hundred steps.
"""

from __future__ import annotations

from collections.abc import Iterable

import torch
from torch import nn

from optimus_policy.common.vision import contiguous_state
from optimus_policy.errors import ConfigError


def buffer_name(parameter_name: str) -> str:
    """The name of a parameter's average in :class:`WeightEMA` (and under ``ema.`` in a
    saved state dict): buffer names cannot hold dots."""
    return parameter_name.replace(".", "__")


class WeightEMA(nn.Module):
    """Averages of a fixed, ordered set of named parameters, stored as buffers."""

    def __init__(self, parameters: Iterable[tuple[str, nn.Parameter]], decay: float) -> None:
        super().__init__()
        if not 0.0 < decay < 1.0:
            raise ConfigError(f"EMA decay must be in (0, 1), got {decay!r}; try 0.9999.")
        self.decay = decay
        self.names: list[str] = []
        for name, parameter in parameters:
            self.names.append(name)
            self.register_buffer(buffer_name(name), parameter.detach().clone())
        # Float (exact up to 16.7M updates), not int: checkpoint averaging averages every
        # float tensor and demands equality of the others, and a count differs between them.
        self.register_buffer("updates", torch.zeros((), dtype=torch.float32))
        # state_dict in eval mode swaps the averages back in here in their inference
        # layout (vision: channels_last); safetensors needs them contiguous.
        self.register_state_dict_post_hook(contiguous_state)

    def averages(self) -> list[torch.Tensor]:
        return [getattr(self, buffer_name(name)) for name in self.names]

    def current_decay(self) -> float:
        n = float(self.updates)
        return min(self.decay, (1.0 + n) / (10.0 + n))

    @torch.no_grad()
    def update(self, parameters: list[nn.Parameter]) -> None:
        """Move every average towards its parameter's current value."""
        weight = 1.0 - self.current_decay()
        torch._foreach_lerp_(self.averages(), [p.detach() for p in parameters], weight)
        self.updates += 1

    @torch.no_grad()
    def swap(self, parameters: list[nn.Parameter]) -> None:
        """Exchange each parameter's data with its average (applying it twice undoes it)."""
        for parameter, average in zip(parameters, self.averages(), strict=True):
            parameter.data, average.data = average.data, parameter.data
