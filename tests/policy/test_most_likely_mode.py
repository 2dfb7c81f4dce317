"""``most_likely_mode``: evaluation acts with the heaviest mode (bin) instead of a sampled one."""

import pytest
import torch

from optimus_policy.common.gmm import gmm_sample

from .conftest import POLICIES, lowdim_rollout_policy, random_gmm_params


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
    policy, frame = lowdim_rollout_policy(kind, most_likely_mode=True)
    actions = []
    for seed in range(3):
        torch.manual_seed(seed)
        policy.reset()
        actions.append(policy.select_action(frame))
    for action in actions[1:]:
        torch.testing.assert_close(action, actions[0], atol=1e-3, rtol=0)
