"""``optimus_bc_mlp``: features of the current frame -> MLP -> GMM (robomimic BC-GMM)."""

from __future__ import annotations

import torch
from torch import nn

from optimus_policy.bc_mlp.configuration_bc_mlp import OptimusBCMLPConfig
from optimus_policy.common.gmm import GMMHead, gmm_log_prob, gmm_sample
from optimus_policy.common.observation import ObservationFeatures
from optimus_policy.common.policy import OptimusPolicy


class OptimusBCMLPPolicy(OptimusPolicy):
    config_class = OptimusBCMLPConfig
    name = "optimus_bc_mlp"

    def __init__(self, config: OptimusBCMLPConfig, **kwargs) -> None:
        super().__init__(config)
        self.features = ObservationFeatures(config)
        layers: list[nn.Module] = []
        width = self.features.dim
        for hidden in config.hidden_dims:
            layers += [nn.Linear(width, hidden), nn.ReLU()]
            width = hidden
        self.mlp = nn.Sequential(*layers)
        self.head = GMMHead(width, config.action_dim, config.gmm_modes, config.gmm_min_std)
        self.init_weight_average()

    def reset(self) -> None:
        """Stateless: nothing to forget between episodes."""

    def _params(self, batch: dict[str, torch.Tensor]):
        frame = {key: value[:, None] for key, value in self.inputs(batch).items()}
        return self.head(self.mlp(self.features(frame)[:, 0]))

    def forward(self, batch: dict[str, torch.Tensor], reduction: str = "mean"):
        nll = -gmm_log_prob(self._params(batch), self.current_action(batch))
        loss = nll.mean() if reduction == "mean" else nll
        return loss, {"nll": float(nll.detach().mean())}

    @torch.inference_mode()
    def predict_action_chunk(self, batch: dict[str, torch.Tensor], **kwargs) -> torch.Tensor:
        return gmm_sample(
            self._params(batch),
            low_noise=self.config.low_noise_eval,
            vote_dim=self.config.gripper_vote_dim,
            most_likely=self.config.most_likely_mode,
        )[:, None]
