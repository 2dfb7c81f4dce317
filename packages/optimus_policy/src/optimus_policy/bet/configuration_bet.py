"""Config of ``optimus_bet``: Behavior Transformer (k-means bins plus offsets)."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from optimus_policy.common.config import OptimusPolicyConfig


@PreTrainedConfig.register_subclass("optimus_bet")
@dataclass
class OptimusBeTConfig(OptimusPolicyConfig):
    """BeT on the same observation transformer: a bin classifier and per-bin offsets.

    Actions are clustered with k-means (``num_bins`` = 24) when the policy is created from
    a dataset; the centres are saved with the weights. Loss: focal loss (gamma 2) on the
    bin of each step's action plus ``offset_loss_scale`` (100) times the MSE of that bin's
    offset, on every step of the window.
    """

    num_bins: int = 24
    offset_loss_scale: float = 100.0
    focal_gamma: float = 2.0
    kmeans_seed: int = 0
    kmeans_max_samples: int = 200_000
    sample_temperature: float = 1.0

    @property
    def observation_delta_indices(self) -> list[int]:
        return list(range(1 - self.context_length, 1))

    @property
    def action_delta_indices(self) -> list[int]:
        return list(range(1 - self.context_length, 1))
