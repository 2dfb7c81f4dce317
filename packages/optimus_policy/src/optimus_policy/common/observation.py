"""Per-timestep observation features: one vector per frame, as robomimic builds tokens.

Each camera goes through its own :class:`VisualEncoder` (64 features); the low-dim keys
(proprioception, and for ``lowdim`` the privileged object state) are concatenated raw
(after LeRobot's normalisation). Images are cropped to ``crop_size``: at random in
training, in the centre otherwise.
"""

from __future__ import annotations

import torch
from torch import nn

from optimus_policy.common.config import OptimusPolicyConfig
from optimus_policy.common.vision import VisualEncoder, crop_images


class ObservationFeatures(nn.Module):
    def __init__(self, config: OptimusPolicyConfig) -> None:
        super().__init__()
        self.camera_keys = config.camera_keys
        self.low_dim_sizes = config.low_dim_sizes()
        self.crop_size = config.crop_size
        if self.camera_keys:
            _, height, width = config.input_features[self.camera_keys[0]].shape
            size = (config.crop_size, config.crop_size) if config.crop_size else (height, width)
            self.encoders = nn.ModuleDict(
                {
                    key.replace(".", "_"): VisualEncoder(
                        size,
                        config.num_keypoints,
                        config.image_feature_dim,
                        pack_for_cpu=config.pack_cpu_encoders,
                        pack_dtype=getattr(torch, config.cpu_encoder_dtype),
                    )
                    for key in self.camera_keys
                }
            )
        self.dim = len(self.camera_keys) * config.image_feature_dim + sum(
            self.low_dim_sizes.values()
        )

    def forward(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """Features for every frame: inputs ``(B, T, ...)`` -> ``(B, T, dim)``."""
        parts = []
        lead = None
        for key in self.camera_keys:
            images = batch[key]
            lead = images.shape[:2]
            flat = images.flatten(0, 1)
            if self.crop_size:
                flat = crop_images(flat, self.crop_size, random=self.training)
            parts.append(self.encoders[key.replace(".", "_")](flat).view(*lead, -1))
        for key in self.low_dim_sizes:
            parts.append(batch[key])
        return torch.cat(parts, dim=-1)
