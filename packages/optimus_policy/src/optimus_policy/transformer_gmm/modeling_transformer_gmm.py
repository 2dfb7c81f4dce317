"""``optimus_transformer_gmm``: the OPTIMUS visuomotor Transformer with a GMM head.

One token per timestep (camera keypoint features and low-dim inputs, linearly projected,
plus a learned position, then LayerNorm and dropout); a causal pre-LN GPT; a 5-mode GMM
on the last token (on every token with the opt-in ``supervise_all_steps``). Matches
robomimic's ``BC_Transformer_GMM`` as OPTIMUS configured it.

Rollouts keep a window of the last ``context_length`` observations. With
``cache_rollout_tokens`` (the default) each step encodes only the newest frame and reuses
the earlier frames' tokens; the naive path re-encodes the whole window every step, as
robomimic does, and stays as the reference. Both give the same actions.
"""

from __future__ import annotations

import torch
from lerobot.utils.constants import ACTION

from optimus_policy.common.gmm import GMMHead, gmm_log_prob, gmm_sample
from optimus_policy.common.init import init_gpt_weights
from optimus_policy.common.policy import OptimusPolicy
from optimus_policy.common.transformer import ObservationTransformer
from optimus_policy.common.window import FrameWindow
from optimus_policy.transformer_gmm.configuration_transformer_gmm import OptimusTransformerGMMConfig


class OptimusTransformerGMMPolicy(OptimusPolicy):
    config_class = OptimusTransformerGMMConfig
    name = "optimus_transformer_gmm"

    def __init__(self, config: OptimusTransformerGMMConfig, **kwargs) -> None:
        super().__init__(config)
        self.transformer = ObservationTransformer(config)
        self.head = GMMHead(
            config.embed_dim, config.action_dim, config.gmm_modes, config.gmm_min_std
        )
        init_gpt_weights(self.head)
        self._window = FrameWindow(config.context_length)
        self.init_weight_average()

    def reset(self) -> None:
        """Forget the rollout window (call at every episode start)."""
        self._window.clear()

    def forward(self, batch: dict[str, torch.Tensor], reduction: str = "mean"):
        """``-log p(a_t)`` on the window's last step (every real step with
        ``supervise_all_steps``)."""
        outputs = self.transformer(self.inputs(batch))
        if not self.config.supervise_all_steps:
            nll = -gmm_log_prob(self.head(outputs[:, -1]), self.current_action(batch))
        else:
            per_step = -gmm_log_prob(self.head(outputs), batch[ACTION])  # (B, T)
            pad = batch.get(f"{ACTION}_is_pad")
            valid = ~pad if pad is not None else torch.ones_like(per_step, dtype=torch.bool)
            nll = (per_step * valid).sum(-1) / valid.sum(-1).clamp(min=1)
        loss = nll.mean() if reduction == "mean" else nll
        return loss, {"nll": float(nll.detach().mean())}

    @torch.inference_mode()
    def predict_action_chunk(self, batch: dict[str, torch.Tensor], **kwargs) -> torch.Tensor:
        output = self.transformer.rollout_step(
            self.inputs(batch), self._window, self.config.cache_rollout_tokens
        )
        return gmm_sample(
            self.head(output),
            low_noise=self.config.low_noise_eval,
            vote_dim=self.config.gripper_vote_dim,
            most_likely=self.config.most_likely_mode,
        )[:, None]
