"""Evaluation's gripper vote: the binary gripper takes the sign the whole distribution favours."""

import pytest
import torch
from torch import distributions as D

from optimus_policy.common.gmm import GMMParams, gmm_sample, probability_positive

from .conftest import POLICIES, lowdim_rollout_policy, make_policy, random_gmm_params


def test_probability_positive_matches_torch_distributions():
    params = random_gmm_params()
    weights = params.logits.softmax(-1)
    above_zero = 1 - D.Normal(params.means[..., -1], params.scales[..., -1]).cdf(torch.zeros(()))
    reference = (weights * above_zero).sum(-1)
    torch.testing.assert_close(probability_positive(params, -1), reference)


def _two_modes() -> GMMParams:
    """A likely mode that opens the gripper and an unlikely one (20%) that closes it."""
    means = torch.tensor([[[0.5, -0.9], [-0.5, 0.9]]]).expand(400, -1, -1)
    scales = torch.full((400, 2, 2), 0.05)
    logits = torch.log(torch.tensor([[0.8, 0.2]])).expand(400, -1)
    return GMMParams(means, scales, logits)


def test_the_vote_overrides_a_sampled_minority_mode_but_not_the_arm():
    params = _two_modes()
    sampled = gmm_sample(params, low_noise=True, generator=torch.Generator().manual_seed(0))
    voted = gmm_sample(
        params, low_noise=True, generator=torch.Generator().manual_seed(0), vote_dim=-1
    )
    minority = sampled[:, 0] < 0
    assert 40 < int(minority.sum()) < 120  # the 20% mode is sampled...
    assert torch.all(sampled[minority, 1] > 0)  # ...and without the vote closes the gripper
    assert torch.all(voted[:, 1] == -1.0)  # the vote keeps it open every time
    torch.testing.assert_close(voted[:, 0], sampled[:, 0])  # the arm still follows the mode


@pytest.mark.parametrize("kind", POLICIES)
def test_every_policy_votes_a_binary_gripper(kind):
    policy, frame = lowdim_rollout_policy(kind, gripper_vote_dim=-1)
    policy.reset()
    grippers = {float(policy.select_action(frame)[0, -1]) for _ in range(5)}
    assert grippers <= {-1.0, 1.0}


def test_a_vote_dim_outside_the_action_fails_clearly():
    with pytest.raises(ValueError, match="gripper_vote_dim=7 is outside the 7-dim action"):
        make_policy(preset="lowdim", gripper_vote_dim=7)
