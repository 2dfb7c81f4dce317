"""How ``optimus-eval`` may change the way a checkpoint acts, without retraining it.

Every override is a field of the policy config that only acting reads; each is applied
to the checkpoint's saved config before the policy is built
(:func:`optimus_policy.checkpoints.load_policy`), so the rollout workers
(``evaluation.workers``) build the same policy as the main process.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

from optimus_policy.common.cpu_features import (
    native_bf16_supported,
    require_bf16_convolutions,
)
from optimus_policy.errors import ConfigError


@dataclass(frozen=True)
class ActingOverrides:
    """``optimus-eval``'s acting flags (picklable, for the rollout workers)."""

    # Decide the gripper (every Optimus action's last dimension) by the whole predicted
    # distribution instead of the sampled mode (``gripper_vote_dim``).
    gripper_vote: bool = False
    # Act with the highest-weight mode instead of a sampled one (``most_likely_mode``).
    most_likely_mode: bool = False
    # A policy trained with an EMA acts with its training weights (``act_with_ema``).
    no_ema: bool = False
    # The packed CPU camera trunk's precision (``cpu_encoder_dtype``); None keeps the saved.
    cpu_encoder_dtype: str | None = None
    # The packed CPU transformer's precision (``cpu_transformer_dtype``); None keeps the saved.
    cpu_transformer_dtype: str | None = None

    def apply(self, config, checkpoint: Path) -> None:
        """Set the overridden fields of ``config``; raise where one cannot apply."""
        if self.gripper_vote:
            config.gripper_vote_dim = -1
        if self.most_likely_mode:
            config.most_likely_mode = True
        if self.no_ema:
            if config.ema_decay is None:
                raise ConfigError(
                    f"--no-ema: {checkpoint} was trained without an EMA of its weights."
                )
            config.act_with_ema = False
        if self.cpu_encoder_dtype is not None:
            if not getattr(config, "camera_keys", None):
                raise ConfigError(
                    f"--cpu-encoder-dtype: {checkpoint} has no cameras, so no camera trunk "
                    "to run in another precision."
                )
            _check_cpu_precision("--cpu-encoder-dtype", "trunk", self.cpu_encoder_dtype, config)
            config.cpu_encoder_dtype = self.cpu_encoder_dtype
        if self.cpu_transformer_dtype is not None:
            if not config.uses_observation_transformer:
                raise ConfigError(
                    f"--cpu-transformer-dtype: {checkpoint} is a {config.type}, which has no "
                    "transformer to run in another precision."
                )
            _check_cpu_precision(
                "--cpu-transformer-dtype", "transformer", self.cpu_transformer_dtype, config
            )
            config.cpu_transformer_dtype = self.cpu_transformer_dtype
        config.check_cpu_dtypes()


def _check_cpu_precision(flag: str, plan: str, dtype: str, config) -> None:
    """Raise unless the policy acts on the CPU and this CPU can run the plan in ``dtype``;
    warn where bf16 would be emulated."""
    if not str(config.device).startswith("cpu"):
        raise ConfigError(
            f"{flag} sets the packed CPU {plan}'s precision, but this policy acts on "
            f"{config.device}; drop the flag or pass --device cpu."
        )
    if dtype == "bfloat16" and plan == "trunk":
        require_bf16_convolutions(f"{flag} bfloat16", f"Drop the flag or pass {flag} float32.")
    if dtype == "bfloat16" and not native_bf16_supported():
        warnings.warn(
            f"{flag} bfloat16: this CPU has no native bf16 products (AVX-512-BF16 or AMX), "
            "so oneDNN emulates them, likely slower than float32.",
            stacklevel=3,
        )
