"""Pre- and post-processing for ``optimus_transformer_gmm`` (``common.processor``).

Inputs are renamed, batched, moved to the device and normalised (``normalization_mapping``);
actions are un-normalised (identity by default) and returned on the CPU.
"""

from __future__ import annotations

from typing import Any

import torch
from lerobot.processor import PolicyAction, PolicyProcessorPipeline

from optimus_policy.common.processor import make_optimus_pre_post_processors
from optimus_policy.transformer_gmm.configuration_transformer_gmm import OptimusTransformerGMMConfig


def make_optimus_transformer_gmm_pre_post_processors(
    config: OptimusTransformerGMMConfig,
    dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None,
) -> tuple[
    PolicyProcessorPipeline[dict[str, Any], dict[str, Any]],
    PolicyProcessorPipeline[PolicyAction, PolicyAction],
]:
    return make_optimus_pre_post_processors(config, dataset_stats)
