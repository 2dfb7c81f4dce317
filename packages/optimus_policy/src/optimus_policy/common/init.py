"""GPT-style initialisation for the non-convolutional layers (as robomimic's GPT)."""

from __future__ import annotations

from torch import nn


def init_gpt_weights(module: nn.Module) -> None:
    """Normal(0, 0.02) weights and zero biases for Linear layers; LayerNorms at identity."""
    for layer in module.modules():
        if isinstance(layer, nn.Linear):
            nn.init.normal_(layer.weight, mean=0.0, std=0.02)
            if layer.bias is not None:
                nn.init.zeros_(layer.bias)
        elif isinstance(layer, nn.LayerNorm):
            nn.init.ones_(layer.weight)
            nn.init.zeros_(layer.bias)
