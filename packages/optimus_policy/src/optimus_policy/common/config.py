"""What every Optimus policy config shares: presets, inputs, GMM, optimiser and schedule.

Presets fix the transformer size and the inputs; explicit fields override them:

============  ======  ======  =====  =========================================
preset        layers  heads   dim    inputs
============  ======  ======  =====  =========================================
``30M``       6       8       256    every camera + ``observation.state``
``100M``      12      16      512    every camera + ``observation.state``
``lowdim``    6       8       256    ``observation.state`` + privileged
                                     ``observation.environment_state``
============  ======  ======  =====  =========================================

The names are the paper's nominal sizes; the real parameter counts (docs/policies.md) depend on the
cameras: with two, ``30M`` has 27.2M parameters and ``100M`` 60.3M, 22.4M of them in the
two ResNet-18 trunks.

Training defaults follow the paper's training table and the OPTIMUS code: AdamW at 1e-4,
betas (0.9, 0.99), weight decay 0.01, linear decay to 1e-5 over 100K steps then constant,
gradient clipping at 1.0, and bf16 autocast on CUDA. The optimiser is PyTorch's fused
AdamW (``optimus_adamw``, :mod:`optimus_policy.common.optimizer`), the same update faster.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from lerobot.configs import NormalizationMode, PreTrainedConfig
from lerobot.configs.types import FeatureType
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE

from optimus_policy.common.optimizer import FusedAdamWConfig
from optimus_policy.common.schedule import LinearDecaySchedulerConfig
from optimus_policy.errors import ConfigError


@dataclass(frozen=True)
class Preset:
    layers: int
    heads: int
    dim: int
    use_images: bool
    low_dim_keys: tuple[str, ...]


PRESETS: dict[str, Preset] = {
    "30M": Preset(6, 8, 256, True, (OBS_STATE,)),
    "100M": Preset(12, 16, 512, True, (OBS_STATE,)),
    "lowdim": Preset(6, 8, 256, False, (OBS_STATE, OBS_ENV_STATE)),
}


@dataclass
class OptimusPolicyConfig(PreTrainedConfig):
    """Fields shared by the Optimus policies; subclasses register a policy type."""

    # Whether the policy runs the observation transformer (common/transformer), whose
    # fields (layers, heads, its CPU plan) otherwise go unused.
    uses_observation_transformer: ClassVar[bool] = True

    preset: str = "30M"
    # None = take the preset's value.
    num_layers: int | None = None
    num_heads: int | None = None
    embed_dim: int | None = None
    use_images: bool | None = None
    low_dim_keys: list[str] | None = None

    context_length: int = 8
    crop_size: int | None = 76
    num_keypoints: int = 32
    image_feature_dim: int = 64
    dropout: float = 0.1
    gmm_modes: int = 5
    gmm_min_std: float = 1e-4
    low_noise_eval: bool = True
    # The action dim that is a binary command (Optimus: -1, the gripper). Set, evaluation
    # gives it the sign the predicted distribution makes more probable instead of the
    # sampled mode's (common/gmm). None = robomimic's plain sampling, as in the paper.
    gripper_vote_dim: int | None = None
    # Evaluation acts with the highest-weight mode (BeT: the most probable bin) instead of
    # sampling one by its weight, as robomimic does. Deterministic; opt-in.
    most_likely_mode: bool = False
    # An exponential moving average of the weights, updated after every optimiser step;
    # evaluation acts with it (common/ema). E.g. 0.9999; None = off, as in the paper.
    ema_decay: float | None = None
    # With an EMA, False acts with the training weights instead (to compare the two on one
    # checkpoint).
    act_with_ema: bool = True
    # Rollouts encode only the newest frame and reuse the window's earlier tokens.
    cache_rollout_tokens: bool = True
    # Acting on a CPU, the camera trunks run with BatchNorm folded and their weights
    # pre-packed for oneDNN (common/packed_trunk): the same outputs, faster. Training and
    # other devices always use the eager trunk.
    pack_cpu_encoders: bool = True
    # The precision of that packed trunk: "bfloat16" runs the two-camera 30M rollout
    # faster on a CPU with native bf16, its features slightly off float32's
    # (benchmarks/policy_latency.py measures both). That shifts every action a little, so
    # float32 (the eager trunk's outputs to rounding) is the default.
    cpu_encoder_dtype: str = "float32"
    # Acting on a CPU, the transformer computes the newest position's output only, and on
    # one thread its products run on weights pre-packed for MKL (common/packed_gpt): the
    # same outputs, faster.
    pack_cpu_transformer: bool = True
    # The precision of that plan's products: "bfloat16" rounds the transformer's weights
    # to bf16 and runs its linears and attention in bf16, LayerNorms and the residual
    # stream in float32, as CPU autocast trains them (README, Policies). Faster on a CPU
    # with native bf16; float32 (the eager stack's outputs to rounding) is the default.
    cpu_transformer_dtype: str = "float32"
    # Autocast precision of training (LeRobot's Accelerator reads it): "bfloat16" /
    # "float16" / "float32"; None picks bfloat16 on CUDA, float32 elsewhere. bfloat16 pays
    # on a CPU with AVX-512-BF16 too (docs/performance.md); the GMM head stays float32 either way.
    dtype: str | None = None

    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {
            # Frames are already floats in [0, 1], as robomimic feeds them.
            "VISUAL": NormalizationMode.IDENTITY,
            # z-scored, with the spread floored (``normalization_std_floor``, common/processor).
            "STATE": NormalizationMode.MEAN_STD,
            "ENV": NormalizationMode.MEAN_STD,
            # Actions are in [-1, 1] and the GMM means are tanh-squashed: keep them as is.
            "ACTION": NormalizationMode.IDENTITY,
        }
    )

    # Added to each input's std before dividing: 1 cm / 0.01 rad, far below the spreads
    # that carry information and far above numerical wobble.
    normalization_std_floor: float = 1e-2

    optimizer_lr: float = 1e-4
    optimizer_final_lr: float = 1e-5
    optimizer_decay_steps: int = 100_000
    optimizer_betas: tuple[float, float] = (0.9, 0.99)
    optimizer_weight_decay: float = 0.01
    optimizer_grad_clip_norm: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.preset not in PRESETS:
            raise ConfigError(f"Unknown preset {self.preset!r}; choose one of {sorted(PRESETS)}.")
        preset = PRESETS[self.preset]
        self.num_layers = preset.layers if self.num_layers is None else self.num_layers
        self.num_heads = preset.heads if self.num_heads is None else self.num_heads
        self.embed_dim = preset.dim if self.embed_dim is None else self.embed_dim
        self.use_images = preset.use_images if self.use_images is None else self.use_images
        if self.low_dim_keys is None:
            self.low_dim_keys = list(preset.low_dim_keys)
        if self.dtype is None:
            self.dtype = "bfloat16" if str(self.device).startswith("cuda") else "float32"
        if self.dtype not in ("bfloat16", "float16", "float32"):
            raise ConfigError(
                f"dtype must be bfloat16, float16 or float32, got {self.dtype!r}; or leave it "
                "unset for bfloat16 on CUDA and float32 elsewhere."
            )
        self.check_cpu_dtypes()
        if not self.normalization_std_floor > 0:
            raise ConfigError(
                f"normalization_std_floor must be positive, got {self.normalization_std_floor!r}; "
                "the default is 1e-2."
            )
        if self.ema_decay is not None and not 0.0 < self.ema_decay < 1.0:
            raise ConfigError(
                f"ema_decay must be in (0, 1) or None (off), got {self.ema_decay!r}; "
                "0.9999 averages over roughly the last 10K steps."
            )
        if self.context_length < 1:
            raise ConfigError(
                f"context_length must be at least 1, got {self.context_length}; the paper's is 8."
            )
        if self.gripper_vote_dim is not None and not isinstance(self.gripper_vote_dim, int):
            raise ConfigError(
                f"gripper_vote_dim must be an int or None, got {self.gripper_vote_dim!r}."
            )

    def check_cpu_dtypes(self) -> None:
        """Raise unless each packed CPU plan's precision is valid and its plan runs."""
        plans = (
            ("cpu_encoder_dtype", "pack_cpu_encoders", "trunk", True),
            (
                "cpu_transformer_dtype",
                "pack_cpu_transformer",
                "transformer",
                self.uses_observation_transformer,
            ),
        )
        for name, pack_flag, plan, exists in plans:
            value = getattr(self, name)
            if value not in ("float32", "bfloat16"):
                raise ConfigError(f"{name} must be float32 or bfloat16, got {value!r}.")
            if value == "float32":
                continue
            if not exists:
                raise ConfigError(f"{name}: {self.type} has no {plan}; leave {name} at float32.")
            if not getattr(self, pack_flag):
                raise ConfigError(
                    f"{name} applies to the packed CPU {plan} only; set {pack_flag}=True "
                    f"or leave {name} at float32."
                )

    # --- inputs ---------------------------------------------------------------------------
    @property
    def camera_keys(self) -> list[str]:
        return sorted(self.image_features) if self.use_images else []

    def low_dim_sizes(self) -> dict[str, int]:
        assert self.low_dim_keys is not None
        return {key: int(self.input_features[key].shape[0]) for key in self.low_dim_keys}

    @property
    def action_dim(self) -> int:
        return int(self.output_features[ACTION].shape[0])

    def validate_features(self) -> None:
        if ACTION not in self.output_features:
            raise ConfigError(
                "The dataset has no 'action' feature to imitate; train on a dataset that "
                "optimus-datagen wrote."
            )
        missing = [k for k in self.low_dim_keys or [] if k not in self.input_features]
        if missing:
            have = sorted(self.input_features)
            raise ConfigError(
                f"Preset {self.preset!r} needs inputs {missing}, which the dataset lacks (it has "
                f"{have}). Pick another preset or set --policy.low_dim_keys."
            )
        if self.use_images and not self.image_features:
            raise ConfigError(
                f"Preset {self.preset!r} uses cameras but the dataset has none; use "
                "--policy.preset=lowdim for state-only datasets."
            )
        dim = self.gripper_vote_dim
        if dim is not None and not -self.action_dim <= dim < self.action_dim:
            raise ConfigError(
                f"gripper_vote_dim={dim} is outside the {self.action_dim}-dim action; use -1 "
                "for the Optimus gripper or None to sample it."
            )
        shapes = {tuple(self.input_features[k].shape) for k in self.camera_keys}
        if len(shapes) > 1:
            raise ConfigError(f"All cameras must have the same image shape, got {sorted(shapes)}.")
        for key in self.low_dim_keys or []:
            feature = self.input_features[key]
            if feature.type not in (FeatureType.STATE, FeatureType.ENV) or len(feature.shape) != 1:
                raise ConfigError(f"{key} is not a flat state vector ({feature}).")

    # --- LeRobot training presets -------------------------------------------------------
    def get_optimizer_preset(self) -> FusedAdamWConfig:
        return FusedAdamWConfig(
            lr=self.optimizer_lr,
            betas=self.optimizer_betas,
            weight_decay=self.optimizer_weight_decay,
            grad_clip_norm=self.optimizer_grad_clip_norm,
        )

    def get_scheduler_preset(self) -> LinearDecaySchedulerConfig:
        return LinearDecaySchedulerConfig(
            decay_steps=self.optimizer_decay_steps,
            final_ratio=self.optimizer_final_lr / self.optimizer_lr,
        )

    @property
    def reward_delta_indices(self) -> None:
        return None
