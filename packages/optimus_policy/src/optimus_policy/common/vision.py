"""robomimic's visual encoder: a ResNet-18 trunk, a spatial softmax and a linear layer.

The trunk is torchvision's ResNet-18 without its pooling and classifier, built with
``weights=None``: nothing is downloaded, and OPTIMUS trains the encoders from scratch.
Images arrive as floats in [0, 1] (not ImageNet-normalised), as in robomimic.
"""

from __future__ import annotations

import torch
import torchvision
from torch import nn

from optimus_policy.common.inference_plan import plan_applies
from optimus_policy.common.packed_trunk import PackedTrunk, packing_supported
from optimus_policy.errors import ConfigError


class SpatialSoftmax(nn.Module):
    """Keypoints from a feature map: the softmax-weighted mean x, y of learned channels.

    A 1x1 convolution makes ``num_keypoints`` attention maps; each map's expected
    coordinate (in [-1, 1]) is a keypoint. Output: ``(B, 2 * num_keypoints)``.
    """

    def __init__(self, in_channels: int, height: int, width: int, num_keypoints: int = 32) -> None:
        super().__init__()
        self.keypoints = nn.Conv2d(in_channels, num_keypoints, kernel_size=1)
        ys, xs = torch.meshgrid(
            torch.linspace(-1.0, 1.0, height), torch.linspace(-1.0, 1.0, width), indexing="ij"
        )
        self.register_buffer("pos_x", xs.reshape(1, 1, -1), persistent=False)
        self.register_buffer("pos_y", ys.reshape(1, 1, -1), persistent=False)
        self.num_keypoints = num_keypoints

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        attention = self.keypoints(features).flatten(2).softmax(dim=-1)  # (B, K, H*W)
        x = (attention * self.pos_x).sum(-1)
        y = (attention * self.pos_y).sum(-1)
        return torch.stack([x, y], dim=-1).flatten(1)


class VisualEncoder(nn.Module):
    """One camera: ResNet-18 trunk -> SpatialSoftmax(32) -> Linear to ``feature_dim``.

    With ``pack_for_cpu`` (and a PyTorch build with oneDNN), acting on a CPU runs the
    trunk through a :class:`PackedTrunk`: BatchNorm folded into the convolutions and the
    weights pre-packed: the same features, faster at batch size one
    (``benchmarks/policy_latency.py`` times both trunks). ``pack_dtype=torch.bfloat16``
    runs that plan in bf16 (faster on CPUs with native bf16, features slightly off
    float32's); training and the eager trunk are unaffected.
    """

    def __init__(
        self,
        image_size: tuple[int, int],
        num_keypoints: int = 32,
        feature_dim: int = 64,
        pack_for_cpu: bool = True,
        pack_dtype: torch.dtype = torch.float32,
    ):
        super().__init__()
        if pack_dtype != torch.float32 and not (pack_for_cpu and packing_supported()):
            raise ConfigError(
                f"A {pack_dtype} trunk exists only as the packed CPU plan, which needs "
                "pack_cpu_encoders and a PyTorch build with oneDNN; leave cpu_encoder_dtype "
                "at float32."
            )
        resnet = torchvision.models.resnet18(weights=None)
        self.trunk = nn.Sequential(*list(resnet.children())[:-2])
        self.register_state_dict_post_hook(contiguous_state)
        self.packed_trunk: PackedTrunk | None = None
        if pack_for_cpu and packing_supported():
            PackedTrunk.check_structure(self.trunk)
            self.packed_trunk = PackedTrunk(pack_dtype)
            self.register_load_state_dict_post_hook(drop_packed_plans)
        with torch.no_grad():
            channels, height, width = self.trunk(torch.zeros(1, 3, *image_size)).shape[1:]
        self.pool = SpatialSoftmax(channels, height, width, num_keypoints)
        self.project = nn.Linear(2 * num_keypoints, feature_dim)
        self.feature_dim = feature_dim

    def train(self, mode: bool = True) -> VisualEncoder:
        """Switch modes; the trunk's weights are channels_last for inference only.

        channels_last runs the two-camera rollout encoders faster on the CPU (the eager
        trunk's rows of ``benchmarks/policy_latency.py``), but the AdamW moments of
        channels_last weights are
        non-contiguous, which LeRobot's safetensors checkpoints refuse: training keeps
        the standard layout. The parameters stay the same objects either way.
        """
        super().train(mode)
        self.trunk.to(memory_format=self._memory_format())
        if self.packed_trunk is not None:
            self.packed_trunk.clear()
        return self

    def _memory_format(self) -> torch.memory_format:
        return torch.contiguous_format if self.training else torch.channels_last

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """``(N, 3, H, W)`` in [0, 1] -> ``(N, feature_dim)``."""
        if self._acting_packed(images):
            features = self.packed_trunk(self.trunk, images)
        else:
            features = self.trunk(images.contiguous(memory_format=self._memory_format()))
        return self.project(self.pool(features))

    def _acting_packed(self, images: torch.Tensor) -> bool:
        # The plan has no backward and folds BatchNorm's running statistics: eval only.
        return self.packed_trunk is not None and plan_applies(self, images, self.trunk[0].weight)


def drop_packed_plans(module: VisualEncoder, incompatible_keys) -> None:
    """A load-state-dict post hook: loading (``assign=True`` included) re-packs."""
    module.packed_trunk.clear()


def contiguous_state(module, state_dict, prefix, local_metadata) -> None:
    """A state-dict post hook: saved weights are contiguous whatever their layout in
    memory (safetensors requires it)."""
    for key, value in state_dict.items():
        if key.startswith(prefix) and isinstance(value, torch.Tensor):
            state_dict[key] = value.contiguous()


def crop_images(
    images: torch.Tensor, size: int, random: bool, generator: torch.Generator | None = None
):
    """Crop ``(N, C, H, W)`` images to ``size`` x ``size``: random per image, or centred.

    robomimic crops 84x84 frames to 76x76 at random during training and in the centre at
    evaluation, so train and test see the same scale.
    """
    height, width = images.shape[-2:]
    if size > min(height, width):
        raise ConfigError(
            f"Crop {size} is larger than the {height}x{width} images; set crop_size at most "
            f"{min(height, width)}, or None for no crop."
        )
    if size == height and size == width:
        return images
    if not random:
        top, left = (height - size) // 2, (width - size) // 2
        return images[..., top : top + size, left : left + size]
    count = images.shape[0]
    tops = torch.randint(0, height - size + 1, (count,), generator=generator, device=images.device)
    lefts = torch.randint(0, width - size + 1, (count,), generator=generator, device=images.device)
    rows = tops[:, None] + torch.arange(size, device=images.device)[None]  # (N, size)
    cols = lefts[:, None] + torch.arange(size, device=images.device)[None]
    index = torch.arange(count, device=images.device)[:, None, None]
    # Gather (N, C, size, size) with advanced indexing on the spatial dims.
    return images.permute(0, 2, 3, 1)[index, rows[:, :, None], cols[:, None, :]].permute(0, 3, 1, 2)
