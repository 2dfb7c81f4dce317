"""The normaliser's std floor: near-constant inputs stay bounded, and the floor is saved."""

import pytest
import torch
from lerobot.processor import PolicyProcessorPipeline

from optimus_policy.common.processor import make_optimus_pre_post_processors

from .conftest import POLICIES, make_policy


def _stats() -> dict[str, dict[str, torch.Tensor]]:
    state_std = torch.full((9,), 0.05)
    state_std[6] = 0.0  # e.g. a roll that never changed in the demos
    return {
        "observation.state": {"mean": torch.zeros(9), "std": state_std},
        "observation.environment_state": {"mean": torch.zeros(14), "std": torch.ones(14)},
        "action": {"mean": torch.zeros(7), "std": torch.ones(7)},
    }


@pytest.mark.parametrize("kind", POLICIES)
def test_a_wobble_in_a_constant_input_stays_small(kind, tmp_path):
    config = make_policy(kind, cameras=0, preset="lowdim").config
    preprocessor, _ = make_optimus_pre_post_processors(config, _stats())
    state = torch.zeros(9)
    state[6] = 1e-6
    state[0] = 0.05
    batch = {"observation.state": state, "observation.environment_state": torch.zeros(14)}
    out = preprocessor(batch)["observation.state"][0]
    assert out[6].abs() < 1e-3  # LeRobot's bare 1e-8 would make this 100
    assert out[0] == pytest.approx(0.05 / (0.05 + config.normalization_std_floor))

    preprocessor.save_pretrained(tmp_path)
    loaded = PolicyProcessorPipeline.from_pretrained(
        tmp_path, config_filename="policy_preprocessor.json"
    )
    floors = [step.eps for step in loaded.steps if hasattr(step, "eps")]
    assert floors == [config.normalization_std_floor]
    assert torch.equal(loaded(batch)["observation.state"], preprocessor(batch)["observation.state"])


def test_the_floor_must_be_positive():
    with pytest.raises(ValueError, match="normalization_std_floor"):
        make_policy(cameras=0, preset="lowdim", normalization_std_floor=0.0)
