"""Config of ``optimus_bc_mlp``: robomimic's BC with an MLP and a GMM head (current frame)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from lerobot.configs import PreTrainedConfig

from optimus_policy.common.config import OptimusPolicyConfig


@PreTrainedConfig.register_subclass("optimus_bc_mlp")
@dataclass
class OptimusBCMLPConfig(OptimusPolicyConfig):
    """Two 1024-unit ReLU layers on the current frame's features, then the GMM head.

    The preset's transformer fields are unused; its inputs apply.
    """

    uses_observation_transformer: ClassVar[bool] = False

    hidden_dims: list[int] = field(default_factory=lambda: [1024, 1024])

    @property
    def observation_delta_indices(self) -> None:
        return None  # the current frame only

    @property
    def action_delta_indices(self) -> None:
        return None  # the current frame's label, from its own row (no window query)
