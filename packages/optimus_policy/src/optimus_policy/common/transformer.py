"""The observation transformer shared by the Transformer-GMM and BeT.

One token per timestep: the frame's features through a Linear layer, plus a learned
position, then LayerNorm and dropout; then the causal GPT. ``tokens`` and ``encode`` are
split so that rollouts can cache each frame's token and re-run only the transformer.
Acting on a CPU, a rollout step runs the transformer through a packed plan
(:mod:`optimus_policy.common.packed_gpt`) that computes the newest position's output only.
"""

from __future__ import annotations

import torch
from torch import nn

from optimus_policy.common.config import OptimusPolicyConfig
from optimus_policy.common.gpt import GPT
from optimus_policy.common.inference_plan import plan_applies
from optimus_policy.common.init import init_gpt_weights
from optimus_policy.common.observation import ObservationFeatures
from optimus_policy.common.packed_gpt import PackedGPT
from optimus_policy.common.window import FrameWindow
from optimus_policy.errors import InputError


class ObservationTransformer(nn.Module):
    def __init__(self, config: OptimusPolicyConfig) -> None:
        super().__init__()
        dim = config.embed_dim
        self.context_length = config.context_length
        self.features = ObservationFeatures(config)
        self.token = nn.Linear(self.features.dim, dim)
        self.position = nn.Parameter(torch.zeros(1, config.context_length, dim))
        self.norm = nn.LayerNorm(dim)
        self.dropout = nn.Dropout(config.dropout)
        self.gpt = GPT(dim, config.num_layers, config.num_heads, config.dropout)
        self.packed_gpt = (
            PackedGPT(getattr(torch, config.cpu_transformer_dtype))
            if config.pack_cpu_transformer
            else None
        )
        for part in (self.token, self.norm, self.gpt):
            init_gpt_weights(part)

    def train(self, mode: bool = True) -> ObservationTransformer:
        super().train(mode)
        if self.packed_gpt is not None:
            self.packed_gpt.clear()
        return self

    def tokens(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """Per-frame tokens before positions: ``(B, T, ...)`` inputs -> ``(B, T, D)``."""
        return self.token(self.features(batch))

    def encode(self, tokens: torch.Tensor) -> torch.Tensor:
        """Transformer outputs ``(B, T, D)``; position ``t`` sees tokens ``<= t`` only."""
        return self.gpt(self._embed(tokens))

    def last_output(self, tokens: torch.Tensor) -> torch.Tensor:
        """``encode(tokens)[:, -1]``, through the packed plan where it applies."""
        x = self._embed(tokens)
        if self.packed_gpt is not None and plan_applies(self, x, self.token.weight):
            return self.packed_gpt(self.gpt, x)
        return self.gpt(x)[:, -1]

    def _embed(self, tokens: torch.Tensor) -> torch.Tensor:
        length = tokens.shape[1]
        if length > self.context_length:
            raise InputError(
                f"{length} tokens exceed the context length {self.context_length}; pass at "
                "most context_length frames."
            )
        return self.dropout(self.norm(tokens + self.position[:, :length]))

    def forward(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.encode(self.tokens(batch))

    def rollout_step(
        self, frame: dict[str, torch.Tensor], window: FrameWindow, cache_tokens: bool
    ) -> torch.Tensor:
        """Output at the newest step, for one new frame (``(B, ...)`` inputs) -> ``(B, D)``.

        With ``cache_tokens`` only the new frame is encoded and the window holds tokens;
        otherwise the window holds raw frames and all of them are re-encoded (robomimic's
        way, kept as the reference).
        """
        if cache_tokens:
            window.push(self.tokens({k: v[:, None] for k, v in frame.items()})[:, 0])
            return self.last_output(window.stacked())
        window.push(frame)
        return self.last_output(self.tokens(window.stacked()))
