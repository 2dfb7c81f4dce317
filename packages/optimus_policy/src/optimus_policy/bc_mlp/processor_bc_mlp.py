"""Pre- and post-processing for ``optimus_bc_mlp`` (``common.processor``)."""

from __future__ import annotations

from typing import Any

import torch
from lerobot.processor import PolicyAction, PolicyProcessorPipeline

from optimus_policy.bc_mlp.configuration_bc_mlp import OptimusBCMLPConfig
from optimus_policy.common.processor import make_optimus_pre_post_processors


def make_optimus_bc_mlp_pre_post_processors(
    config: OptimusBCMLPConfig,
    dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None,
) -> tuple[
    PolicyProcessorPipeline[dict[str, Any], dict[str, Any]],
    PolicyProcessorPipeline[PolicyAction, PolicyAction],
]:
    return make_optimus_pre_post_processors(config, dataset_stats)
