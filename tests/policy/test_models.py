"""The policies' architecture: sizes, likelihood, causality, learning, caching, round trips."""

import pytest
import torch
from torch import distributions as D

from optimus_policy.common.gmm import GMMHead, GMMParams, gmm_log_prob, gmm_sample

from .conftest import (
    POLICIES,
    assert_same_rollout,
    make_policy,
    random_gmm_params,
    training_batch,
)


@pytest.mark.parametrize(
    "preset, cameras, millions",
    [("lowdim", 2, 4.77), ("30M", 2, 27.19), ("100M", 2, 60.34), ("30M", 1, 15.98)],
)
def test_presets_have_the_documented_sizes(preset, cameras, millions):
    policy = make_policy(preset=preset, cameras=cameras)
    count = sum(p.numel() for p in policy.parameters()) / 1e6
    assert count == pytest.approx(millions, abs=0.01)
    config = policy.config
    expected = {"lowdim": (6, 8, 256), "30M": (6, 8, 256), "100M": (12, 16, 512)}[preset]
    assert (config.num_layers, config.num_heads, config.embed_dim) == expected
    assert bool(config.camera_keys) == (preset != "lowdim")


def test_unknown_preset_and_missing_inputs_fail_clearly():
    with pytest.raises(ValueError, match="preset"):
        make_policy(preset="7B")
    with pytest.raises(ValueError, match="lowdim"):
        make_policy(preset="30M", cameras=0)


def test_gmm_log_prob_matches_torch_distributions():
    params = random_gmm_params()
    actions = torch.rand(6, 7, generator=torch.Generator().manual_seed(1)) * 2 - 1
    reference = D.MixtureSameFamily(
        D.Categorical(logits=params.logits), D.Independent(D.Normal(params.means, params.scales), 1)
    ).log_prob(actions)
    torch.testing.assert_close(gmm_log_prob(params, actions), reference, rtol=1e-5, atol=1e-5)


def test_the_gmm_head_stays_in_float32_under_bf16_autocast():
    # bf16 rounds means near 1 by up to 0.002, a fifth of a 0.01 scale: the head must not.
    head = GMMHead(16, 7, modes=5, min_std=0.01)
    features = torch.randn(4, 16, generator=torch.Generator().manual_seed(0))
    reference = head(features)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        mixed = head(features)
        assert torch.nn.Linear(16, 7)(features).dtype == torch.bfloat16  # autocast is on
    for name in ("means", "scales", "logits"):
        assert getattr(mixed, name).dtype == torch.float32, name
        torch.testing.assert_close(getattr(mixed, name), getattr(reference, name))


def test_low_noise_sampling_returns_a_mode_mean():
    means = torch.tensor([[[0.5, -0.5], [-0.25, 0.75]]])
    params = GMMParams(means, torch.ones(1, 2, 2), torch.tensor([[0.0, 50.0]]))
    sample = gmm_sample(params, low_noise=True, generator=torch.Generator().manual_seed(0))
    torch.testing.assert_close(sample, means[:, 1], atol=1e-3, rtol=0)


def test_changing_a_future_frame_leaves_earlier_outputs_unchanged():
    policy = make_policy(preset="30M").eval()
    batch = training_batch(policy, batch_size=2)
    inputs = policy.inputs(batch)
    with torch.no_grad():
        before = policy.transformer(inputs)
        changed = {k: v.clone() for k, v in inputs.items()}
        for value in changed.values():
            value[:, 5:] = torch.rand_like(value[:, 5:])
        after = policy.transformer(changed)
    torch.testing.assert_close(after[:, :5], before[:, :5])
    assert not torch.allclose(after[:, 5:], before[:, 5:])


@pytest.mark.parametrize("kind", list(POLICIES))
def test_one_optimizer_step_lowers_the_loss(kind):
    torch.manual_seed(0)
    policy = make_policy(kind, preset="lowdim", dropout=0.0)
    if kind == "optimus_bet":  # no dataset to cluster here: spread the bins at random
        policy.bin_centres.copy_(torch.rand_like(policy.bin_centres) * 2 - 1)
    batch = training_batch(policy)
    optimizer = torch.optim.AdamW(policy.parameters(), lr=1e-4)  # the paper's rate
    policy.train()
    first, _ = policy(batch)
    optimizer.zero_grad()
    first.backward()
    optimizer.step()
    second, _ = policy(batch)
    assert second.item() < first.item()


def test_cached_rollout_matches_the_naive_one():
    torch.manual_seed(0)
    policy = make_policy(preset="30M").eval()
    frames = [
        {
            k: v[:, 0]
            for k, v in training_batch(policy, batch_size=1, seed=s).items()
            if k != "action"
        }
        for s in range(11)
    ]
    actions = {}
    for cached in (True, False):
        policy.config.cache_rollout_tokens = cached
        policy.reset()
        torch.manual_seed(7)
        actions[cached] = torch.stack([policy.select_action(frame) for frame in frames])
    torch.testing.assert_close(actions[True], actions[False], atol=2e-5, rtol=0)


@pytest.mark.parametrize(
    "kind, preset", [(kind, "lowdim") for kind in POLICIES] + [("optimus_transformer_gmm", "30M")]
)
def test_save_and_load_give_identical_actions(kind, preset, tmp_path):
    """Also from eval mode, where the camera trunks run channels_last."""
    torch.manual_seed(0)
    policy = make_policy(kind, preset=preset).eval()
    if kind == "optimus_bet":
        policy.bin_centres.copy_(torch.rand_like(policy.bin_centres) * 2 - 1)
    policy.save_pretrained(tmp_path)
    assert (tmp_path / "model.safetensors").is_file() and (tmp_path / "config.json").is_file()
    loaded = type(policy).from_pretrained(tmp_path).eval()
    frames = [
        {
            k: v[:, 0]
            if v.dim() > 2
            and k.startswith("observation")
            and policy.config.observation_delta_indices
            else v
            for k, v in training_batch(policy, batch_size=1, seed=s).items()
            if k.startswith("observation")
        }
        for s in range(4)
    ]
    assert_same_rollout(policy, loaded, frames, seed=3)
