"""``optimus_bet``: Behavior Transformer (Shafiullah et al. 2022) on the Optimus encoders.

The transformer predicts, at every step, a distribution over k-means action bins and an
offset for every bin; the action is a sampled bin's centre plus its offset.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from lerobot.utils.constants import ACTION
from torch import nn

from optimus_policy.bet.configuration_bet import OptimusBeTConfig
from optimus_policy.bet.kmeans import dataset_actions, fit_bins
from optimus_policy.common.init import init_gpt_weights
from optimus_policy.common.policy import OptimusPolicy
from optimus_policy.common.transformer import ObservationTransformer
from optimus_policy.common.window import FrameWindow


def focal_loss(logits: torch.Tensor, target: torch.Tensor, gamma: float) -> torch.Tensor:
    """``-(1 - p_t)^gamma log p_t`` per element."""
    log_p = logits.log_softmax(-1).gather(-1, target[..., None]).squeeze(-1)
    return -((1 - log_p.exp()) ** gamma) * log_p


class OptimusBeTPolicy(OptimusPolicy):
    config_class = OptimusBeTConfig
    name = "optimus_bet"

    def __init__(self, config: OptimusBeTConfig, dataset_meta=None, **kwargs) -> None:
        super().__init__(config)
        bins, action_dim = config.num_bins, config.action_dim
        self.transformer = ObservationTransformer(config)
        self.bin_logits = nn.Linear(config.embed_dim, bins)
        self.offsets = nn.Linear(config.embed_dim, bins * action_dim)
        init_gpt_weights(self.bin_logits)
        init_gpt_weights(self.offsets)
        centres = torch.zeros(bins, action_dim)
        if dataset_meta is not None:  # a fresh policy for training; loading restores them
            actions = dataset_actions(dataset_meta.root)
            centres = torch.from_numpy(
                fit_bins(actions, bins, config.kmeans_seed, config.kmeans_max_samples)
            )
        self.register_buffer("bin_centres", centres)
        self._window = FrameWindow(config.context_length)
        self.init_weight_average()

    def reset(self) -> None:
        self._window.clear()

    def _heads(self, outputs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        offsets = self.offsets(outputs).view(*outputs.shape[:-1], self.config.num_bins, -1)
        return self.bin_logits(outputs), offsets

    def forward(self, batch: dict[str, torch.Tensor], reduction: str = "mean"):
        logits, offsets = self._heads(self.transformer(self.inputs(batch)))
        actions = batch[ACTION]  # (B, T, A)
        target = torch.cdist(actions, self.bin_centres[None].expand(len(actions), -1, -1)).argmin(
            -1
        )
        chosen = offsets.gather(
            -2, target[..., None, None].expand(*target.shape, 1, actions.shape[-1])
        ).squeeze(-2)
        offset_error = F.mse_loss(
            chosen, actions - self.bin_centres[target], reduction="none"
        ).mean(-1)
        per_step = focal_loss(logits, target, self.config.focal_gamma)
        per_step = per_step + self.config.offset_loss_scale * offset_error
        pad = batch.get(f"{ACTION}_is_pad")
        valid = ~pad if pad is not None else torch.ones_like(per_step, dtype=torch.bool)
        per_sample = (per_step * valid).sum(-1) / valid.sum(-1).clamp(min=1)
        loss = per_sample.mean() if reduction == "mean" else per_sample
        return loss, {"bet_loss": float(per_sample.detach().mean())}

    @torch.inference_mode()
    def predict_action_chunk(self, batch: dict[str, torch.Tensor], **kwargs) -> torch.Tensor:
        output = self.transformer.rollout_step(
            self.inputs(batch), self._window, self.config.cache_rollout_tokens
        )
        logits, offsets = self._heads(output)
        probabilities = (logits / self.config.sample_temperature).softmax(-1)
        if self.config.most_likely_mode:
            chosen = probabilities.argmax(-1)
        else:
            chosen = torch.multinomial(probabilities, 1)[:, 0]
        index = chosen[:, None, None].expand(-1, 1, offsets.shape[-1])
        action = self.bin_centres[chosen] + offsets.gather(1, index)[:, 0]
        dim = self.config.gripper_vote_dim
        if dim is not None:
            # Each bin's own action (centre plus offset) votes with its probability.
            per_bin = self.bin_centres[None, :, dim] + offsets[..., dim]
            closes = (probabilities * (per_bin > 0)).sum(-1) > 0.5
            action[:, dim] = torch.where(closes, 1.0, -1.0).to(action.dtype)
        return action.clamp(-1.0, 1.0)[:, None]
