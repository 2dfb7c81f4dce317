"""The pre/post-processing pipeline every Optimus policy uses: LeRobot's default one.

Rename -> batch -> device -> normalise, and un-normalise -> CPU, with one change: the
normaliser divides by ``std + normalization_std_floor`` instead of ``std + 1e-8``. TAMP
data has inputs that barely vary (a resting cube's height and tilt, the gripper's roll);
with LeRobot's 1e-8 a micrometre wobble at rollout time becomes a huge, never-seen input.
Raw inputs avoid that but leave the centimetre offsets that matter small next to the
metre-scale positions. The floor is saved with the checkpoint.
"""

from __future__ import annotations

from typing import Any

import torch
from lerobot.processor import (
    PolicyAction,
    PolicyProcessorPipeline,
    make_default_policy_processor_steps,
    make_policy_processor_pipelines,
)

from optimus_policy.common.config import OptimusPolicyConfig


def make_optimus_pre_post_processors(
    config: OptimusPolicyConfig,
    dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None,
) -> tuple[
    PolicyProcessorPipeline[dict[str, Any], dict[str, Any]],
    PolicyProcessorPipeline[PolicyAction, PolicyAction],
]:
    steps = make_default_policy_processor_steps(
        config, dataset_stats, normalizer_device=config.device
    )
    steps.normalize.eps = config.normalization_std_floor
    steps.unnormalize.eps = config.normalization_std_floor
    return make_policy_processor_pipelines(
        input_steps=[
            steps.rename_observations,
            steps.add_batch_dim,
            steps.to_device,
            steps.normalize,
        ],
        output_steps=[steps.unnormalize, steps.to_cpu],
    )
