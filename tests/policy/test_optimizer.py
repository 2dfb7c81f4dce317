"""The fused AdamW preset makes the same update as LeRobot's own AdamW."""

import torch
from lerobot.optim import AdamWConfig

from optimus_policy.common.optimizer import FusedAdamWConfig


def _train(config, steps: int = 5) -> list[torch.Tensor]:
    torch.manual_seed(0)
    model = torch.nn.Sequential(torch.nn.Linear(6, 32), torch.nn.GELU(), torch.nn.Linear(32, 2))
    optimizer = config.build(model.parameters())
    inputs, targets = torch.randn(64, 6), torch.randn(64, 2)
    for _ in range(steps):
        optimizer.zero_grad()
        torch.nn.functional.mse_loss(model(inputs), targets).backward()
        optimizer.step()
    return [p.detach().clone() for p in model.parameters()]


def test_fused_adamw_matches_lerobots_adamw():
    settings = dict(lr=1e-2, betas=(0.9, 0.99), weight_decay=0.01, grad_clip_norm=1.0)
    fused = FusedAdamWConfig(**settings)
    assert fused.type == "optimus_adamw" and fused.build([torch.nn.Parameter(torch.ones(1))])
    for ours, reference in zip(_train(fused), _train(AdamWConfig(**settings)), strict=True):
        torch.testing.assert_close(ours, reference, rtol=1e-5, atol=1e-6)
    unchanged = _train(AdamWConfig(**settings), steps=0)
    assert not torch.allclose(_train(fused)[0], unchanged[0])


def test_every_policy_trains_with_the_fused_preset():
    from optimus_policy import (
        OptimusBCMLPConfig,
        OptimusBCRNNConfig,
        OptimusBeTConfig,
        OptimusTransformerGMMConfig,
    )

    for config_class in (
        OptimusTransformerGMMConfig,
        OptimusBCMLPConfig,
        OptimusBCRNNConfig,
        OptimusBeTConfig,
    ):
        preset = config_class(preset="lowdim").get_optimizer_preset()
        assert isinstance(preset, FusedAdamWConfig) and preset.fused
        assert preset.lr == 1e-4 and preset.betas == (0.9, 0.99) and preset.grad_clip_norm == 1.0
