"""What every Optimus policy class shares on top of LeRobot's ``PreTrainedPolicy``."""

from __future__ import annotations

import torch
from lerobot.policies.pretrained import PreTrainedPolicy

from optimus_policy.common.config import OptimusPolicyConfig


class OptimusPolicy(PreTrainedPolicy):
    """Selects the configured inputs and runs rollouts in eval mode without autograd."""

    config_class = OptimusPolicyConfig
    name = "optimus_policy"

    def __init__(self, config: OptimusPolicyConfig) -> None:
        super().__init__(config)
        config.validate_features()
        self.config = config
        self.input_keys = [*config.camera_keys, *config.low_dim_sizes()]

    def inputs(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        return {key: batch[key] for key in self.input_keys}

    def get_optim_params(self):
        return self.parameters()

    @torch.inference_mode()
    def select_action(self, batch: dict[str, torch.Tensor], **kwargs) -> torch.Tensor:
        """One action ``(B, A)`` for the newest observation ``batch`` (no time axis)."""
        if self.training:  # rollouts never use dropout or random crops
            self.eval()
        return self.predict_action_chunk(batch)[:, 0]
