"""``optimus_bc_rnn``: per-frame features -> LSTM -> GMM at every step (robomimic BC-RNN)."""

from __future__ import annotations

import torch
from lerobot.utils.constants import ACTION
from torch import nn

from optimus_policy.bc_rnn.configuration_bc_rnn import OptimusBCRNNConfig
from optimus_policy.bc_rnn.lstm_step import lstm_step
from optimus_policy.common.gmm import GMMHead, gmm_log_prob, gmm_sample
from optimus_policy.common.observation import ObservationFeatures
from optimus_policy.common.policy import OptimusPolicy


class OptimusBCRNNPolicy(OptimusPolicy):
    config_class = OptimusBCRNNConfig
    name = "optimus_bc_rnn"

    def __init__(self, config: OptimusBCRNNConfig, **kwargs) -> None:
        super().__init__(config)
        self.features = ObservationFeatures(config)
        self.rnn = nn.LSTM(
            self.features.dim, config.rnn_hidden_dim, config.rnn_layers, batch_first=True
        )
        self.head = GMMHead(
            config.rnn_hidden_dim, config.action_dim, config.gmm_modes, config.gmm_min_std
        )
        self._hidden: tuple[torch.Tensor, torch.Tensor] | None = None
        self._steps = 0
        self.init_weight_average()

    def reset(self) -> None:
        self._hidden, self._steps = None, 0

    def forward(self, batch: dict[str, torch.Tensor], reduction: str = "mean"):
        outputs, _ = self.rnn(self.features(self.inputs(batch)))
        nll = -gmm_log_prob(self.head(outputs), batch[ACTION])  # (B, T)
        valid = (
            ~batch[f"{ACTION}_is_pad"]
            if f"{ACTION}_is_pad" in batch
            else torch.ones_like(nll, dtype=torch.bool)
        )
        per_sample = (nll * valid).sum(-1) / valid.sum(-1).clamp(min=1)
        loss = per_sample.mean() if reduction == "mean" else per_sample
        return loss, {"nll": float(per_sample.detach().mean())}

    @torch.inference_mode()
    def predict_action_chunk(self, batch: dict[str, torch.Tensor], **kwargs) -> torch.Tensor:
        period = self.config.rollout_hidden_reset
        if period is not None and self._steps % period == 0:
            self._hidden = None
        frame = {key: value[:, None] for key, value in self.inputs(batch).items()}
        features = self.features(frame)
        if features.device.type == "cpu":  # oneDNN's LSTM is slow at one step (lstm_step)
            self._hidden = lstm_step(self.rnn, features[:, -1], self._hidden)
            output = self._hidden[0][-1]
        else:
            outputs, self._hidden = self.rnn(features, self._hidden)
            output = outputs[:, -1]
        self._steps += 1
        return gmm_sample(
            self.head(output),
            low_noise=self.config.low_noise_eval,
            vote_dim=self.config.gripper_vote_dim,
            most_likely=self.config.most_likely_mode,
        )[:, None]
