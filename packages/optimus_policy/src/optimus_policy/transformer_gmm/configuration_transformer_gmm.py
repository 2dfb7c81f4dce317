"""Config of ``optimus_transformer_gmm``, the OPTIMUS policy (robomimic's BC-Transformer-GMM)."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs import PreTrainedConfig

from optimus_policy.common.config import OptimusPolicyConfig


@PreTrainedConfig.register_subclass("optimus_transformer_gmm")
@dataclass
class OptimusTransformerGMMConfig(OptimusPolicyConfig):
    """A causal transformer over ``context_length`` observation tokens with a GMM head.

    Trained on the last token's action likelihood, as the paper and robomimic's default
    do; observation windows come from LeRobot's ``delta_timestamps`` (the current frame and
    the ``context_length - 1`` before it).

    ``supervise_all_steps`` (robomimic's ``algo.transformer.supervise_all_steps``, off
    there too) also scores every earlier token against its own step's action, so a window
    gives ``context_length`` labels instead of one. The causal mask keeps each of them an
    honest prediction from its own past; padded steps before an episode's start are left
    out. The rollout is unchanged (it still acts on the last token).
    """

    supervise_all_steps: bool = False

    @property
    def observation_delta_indices(self) -> list[int]:
        return list(range(1 - self.context_length, 1))

    @property
    def action_delta_indices(self) -> list[int] | None:
        # None, not [0]: LeRobot then takes the label from the frame's own row. A window,
        # even of one step, is a second query per sample, and with `datasets` 4.8 each
        # query deep-copies the dataset's features: a quarter of the loader's time here.
        return self.observation_delta_indices if self.supervise_all_steps else None
