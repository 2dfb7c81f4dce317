"""Pre- and post-processing for ``optimus_bc_rnn`` (``common.processor``)."""

from __future__ import annotations

from typing import Any

import torch
from lerobot.processor import PolicyAction, PolicyProcessorPipeline

from optimus_policy.bc_rnn.configuration_bc_rnn import OptimusBCRNNConfig
from optimus_policy.common.processor import make_optimus_pre_post_processors


def make_optimus_bc_rnn_pre_post_processors(
    config: OptimusBCRNNConfig,
    dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None,
) -> tuple[
    PolicyProcessorPipeline[dict[str, Any], dict[str, Any]],
    PolicyProcessorPipeline[PolicyAction, PolicyAction],
]:
    return make_optimus_pre_post_processors(config, dataset_stats)
