"""Config of ``optimus_bc_rnn``: robomimic's BC-RNN with a GMM head."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from lerobot.configs import PreTrainedConfig

from optimus_policy.common.config import OptimusPolicyConfig


@PreTrainedConfig.register_subclass("optimus_bc_rnn")
@dataclass
class OptimusBCRNNConfig(OptimusPolicyConfig):
    """A 2-layer LSTM (hidden 1000) over sequences of ``rnn_horizon`` frames, GMM per step.

    Trained on sequences of 10 consecutive steps (loss on every step, padded steps past an
    episode's end masked). In rollouts the hidden state is carried from step to step and,
    as robomimic does, re-initialised every ``rnn_horizon`` steps, which matches the
    sequence length it was trained on; ``rollout_hidden_reset=None`` carries it through
    the whole episode instead.
    """

    uses_observation_transformer: ClassVar[bool] = False

    rnn_hidden_dim: int = 1000
    rnn_layers: int = 2
    rnn_horizon: int = 10
    rollout_hidden_reset: int | None = 10

    @property
    def observation_delta_indices(self) -> list[int]:
        return list(range(self.rnn_horizon))

    @property
    def action_delta_indices(self) -> list[int]:
        return list(range(self.rnn_horizon))
