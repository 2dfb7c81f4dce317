"""Config of ``optimus_transformer_gmm``, the OPTIMUS policy (robomimic's BC-Transformer-GMM)."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from optimus_policy.common.config import OptimusPolicyConfig


@PreTrainedConfig.register_subclass("optimus_transformer_gmm")
@dataclass
class OptimusTransformerGMMConfig(OptimusPolicyConfig):
    """A causal transformer over ``context_length`` observation tokens with a GMM head.

    Trained on the last token's action likelihood; observation windows come from LeRobot's
    ``delta_timestamps`` (the current frame and the ``context_length - 1`` before it).
    """

    @property
    def observation_delta_indices(self) -> list[int]:
        return list(range(1 - self.context_length, 1))

    @property
    def action_delta_indices(self) -> list[int]:
        return [0]
