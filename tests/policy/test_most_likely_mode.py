"""``most_likely_mode``: evaluation acts with the heaviest mode (bin) instead of a sampled one."""

import pytest
import torch

from optimus_policy.common.gmm import gmm_sample

from .conftest import POLICIES, make_policy, random_gmm_params, training_batch


def test_the_heaviest_mode_acts_whatever_the_random_stream():
    params = random_gmm_params(batch=64)
    heaviest = params.logits.argmax(-1)
    expected = params.means[torch.arange(64), heaviest]
    for seed in range(3):
        action = gmm_sample(
            params, low_noise=True, generator=torch.Generator().manual_seed(seed), most_likely=True
        )
        torch.testing.assert_close(action, expected, atol=1e-3, rtol=0)
    sampled = gmm_sample(params, low_noise=True, generator=torch.Generator().manual_seed(0))
    assert not torch.allclose(sampled, expected, atol=1e-3)  # sampling picks other modes too


@pytest.mark.parametrize("kind", POLICIES)
def test_every_policy_acts_deterministically(kind):
    torch.manual_seed(0)
    policy = make_policy(kind, preset="lowdim", most_likely_mode=True).eval()
    if kind == "optimus_bet":
        policy.bin_centres.copy_(torch.rand_like(policy.bin_centres) * 2 - 1)
    frame = {
        k: v[:, 0] if v.dim() > 2 and policy.config.observation_delta_indices else v
        for k, v in training_batch(policy, batch_size=1).items()
        if k.startswith("observation")
    }
    actions = []
    for seed in range(3):
        torch.manual_seed(seed)
        policy.reset()
        actions.append(policy.select_action(frame))
    for action in actions[1:]:
        torch.testing.assert_close(action, actions[0], atol=1e-3, rtol=0)
