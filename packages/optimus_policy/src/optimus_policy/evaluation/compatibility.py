"""Fail before the first rollout when a checkpoint's inputs do not fit the env's observations.

Without this check a mismatch surfaces as a matrix-shape error deep inside the encoder, or
not at all where shapes happen to broadcast. The usual causes: a checkpoint evaluated
against another task's dataset (a different number of objects), a camera the dataset's
env does not render, or data recorded with an older observation layout.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from gymnasium import spaces

from optimus_policy.errors import CheckpointError

# How LeRobot's ``preprocess_observation`` names the env's observation keys.
LOW_DIM_FEATURES = {
    "agent_pos": "observation.state",
    "environment_state": "observation.environment_state",
}


def observed_feature_shapes(observation_space: spaces.Dict) -> dict[str, tuple[int, ...]]:
    """The policy-input shapes an env observation turns into (images channel-first)."""
    shapes = {
        feature: tuple(observation_space[key].shape)
        for key, feature in LOW_DIM_FEATURES.items()
        if key in observation_space.spaces
    }
    if "pixels" in observation_space.spaces:
        for camera, box in observation_space["pixels"].spaces.items():
            height, width, channels = box.shape
            shapes[f"observation.images.{camera}"] = (channels, height, width)
    return shapes


def check_policy_fits_env(
    input_features: Mapping[str, Any], observation_space: spaces.Dict, env_id: str
) -> None:
    """Raise ``ValueError`` naming every input the env does not provide at the right shape."""
    observed = observed_feature_shapes(observation_space)
    mismatches = []
    for key, feature in input_features.items():
        if key not in observed:
            mismatches.append(f"{key} is not observed (the env gives {sorted(observed)})")
        elif tuple(feature.shape) != observed[key]:
            mismatches.append(
                f"{key} has shape {tuple(feature.shape)} in the checkpoint but "
                f"{observed[key]} in the env"
            )
    if mismatches:
        raise CheckpointError(
            f"The checkpoint does not fit {env_id}'s observations: {'; '.join(mismatches)}. "
            "Evaluate it with a dataset of the task and cameras it was trained on; if that "
            "dataset came from an older optimus-datagen, regenerate it and retrain."
        )
