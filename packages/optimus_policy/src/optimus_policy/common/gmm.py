"""The Gaussian-mixture action head and its likelihood (robomimic's GMM, K = 5).

Means go through ``tanh`` (actions live in [-1, 1]), scales through ``softplus`` plus a
floor of 1e-4, and mixture weights are logits. Training minimises ``-log p(a)``. At
evaluation robomimic's *low-noise* mode sets every scale to the floor, so the action is
(almost exactly) the mean of a sampled mode: the policy commits to one behaviour instead
of averaging modes or adding noise.

A binary action dimension (the Optimus gripper: ``> 0`` closes) can optionally be decided
by the whole mixture instead (``vote_dim``): it takes the sign that the mixture makes more
probable, ``P(a > 0) = sum_k w_k Phi(mu_k / sigma_k)``. Sampling a mode per step lets a
low-weight mode that disagrees about the gripper open it mid-carry, so rollouts toggle
the gripper far more often per episode than the expert's twice (evaluation reports the
gripper changes per episode).

``most_likely`` replaces the sampled mode by the highest-weight one, so the action no
longer depends on the random stream at all (with low noise): a mode that carries 10% of
the weight then never acts, where sampling lets it act on one step in ten.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn


@dataclass
class GMMParams:
    means: torch.Tensor  # (..., K, A)
    scales: torch.Tensor  # (..., K, A)
    logits: torch.Tensor  # (..., K)


class GMMHead(nn.Module):
    def __init__(self, in_dim: int, action_dim: int, modes: int = 5, min_std: float = 1e-4):
        super().__init__()
        self.modes, self.action_dim, self.min_std = modes, action_dim, min_std
        self.mean = nn.Linear(in_dim, modes * action_dim)
        self.scale = nn.Linear(in_dim, modes * action_dim)
        self.logits = nn.Linear(in_dim, modes)

    def forward(self, h: torch.Tensor) -> GMMParams:
        """The mixture for features ``h``, always in float32.

        Under bf16 autocast the Linear layers would return bf16, whose 8-bit mantissa
        spaces values between 0.5 and 1 by 0.004: with a 0.01 scale floor a mean's
        rounding alone would move ``(a - mean) / scale`` by up to 0.2, so the likelihood
        would train on rounding. The head is a few thousand multiply-adds, so running it
        in float32 costs nothing next to the trunk that autocast speeds up.
        """
        shape = (*h.shape[:-1], self.modes, self.action_dim)
        with torch.autocast(h.device.type, enabled=False):
            h = h.float()
            return GMMParams(
                means=torch.tanh(self.mean(h)).view(shape),
                scales=(F.softplus(self.scale(h)) + self.min_std).view(shape),
                logits=self.logits(h),
            )


def gmm_log_prob(params: GMMParams, actions: torch.Tensor) -> torch.Tensor:
    """``log p(actions)`` of the mixture; ``actions`` is ``(..., A)``, the result ``(...)``."""
    diff = (actions.unsqueeze(-2) - params.means) / params.scales
    component = -0.5 * diff.pow(2).sum(-1) - params.scales.log().sum(-1)
    component = component - 0.5 * params.means.shape[-1] * math.log(2 * math.pi)
    return torch.logsumexp(component + params.logits.log_softmax(-1), dim=-1)


def probability_positive(params: GMMParams, dim: int) -> torch.Tensor:
    """``P(a[dim] > 0)`` under the mixture, per batch element."""
    weights = params.logits.softmax(-1)
    z = params.means[..., dim] / params.scales[..., dim]
    return (weights * 0.5 * (1.0 + torch.erf(z / math.sqrt(2.0)))).sum(-1)


def gmm_sample(
    params: GMMParams,
    low_noise: bool,
    generator: torch.Generator | None = None,
    vote_dim: int | None = None,
    most_likely: bool = False,
) -> torch.Tensor:
    """One action per batch element: a sampled mode (the heaviest if ``most_likely``),
    plus noise (tiny if ``low_noise``).

    With ``vote_dim``, that dimension is instead +1 or -1, whichever sign the mixture
    makes more probable (see the module docstring).
    """
    if most_likely:
        modes = params.logits.argmax(-1)
    else:
        probabilities = params.logits.softmax(-1).reshape(-1, params.logits.shape[-1])
        modes = torch.multinomial(probabilities, 1, generator=generator)
        modes = modes.view(params.logits.shape[:-1])
    index = modes[..., None, None].expand(*modes.shape, 1, params.means.shape[-1])
    mean = params.means.gather(-2, index).squeeze(-2)
    scale = params.scales.gather(-2, index).squeeze(-2)
    if low_noise:
        scale = torch.full_like(scale, 1e-4)
    noise = torch.randn(mean.shape, generator=generator, device=mean.device, dtype=mean.dtype)
    action = mean + scale * noise
    if vote_dim is not None:
        closes = probability_positive(params, vote_dim) > 0.5
        action[..., vote_dim] = torch.where(closes, 1.0, -1.0).to(action.dtype)
    return action
