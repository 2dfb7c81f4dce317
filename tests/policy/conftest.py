"""Policy configs and batches built from plain feature descriptions (no dataset needed)."""

import pytest
import torch
from lerobot.configs.types import FeatureType, PolicyFeature

import optimus_policy  # noqa: F401  (registers the policy types)
from optimus_policy.bc_mlp.configuration_bc_mlp import OptimusBCMLPConfig
from optimus_policy.bc_mlp.modeling_bc_mlp import OptimusBCMLPPolicy
from optimus_policy.bc_rnn.configuration_bc_rnn import OptimusBCRNNConfig
from optimus_policy.bc_rnn.modeling_bc_rnn import OptimusBCRNNPolicy
from optimus_policy.bet.configuration_bet import OptimusBeTConfig
from optimus_policy.bet.modeling_bet import OptimusBeTPolicy
from optimus_policy.common.gmm import GMMParams
from optimus_policy.transformer_gmm.configuration_transformer_gmm import OptimusTransformerGMMConfig
from optimus_policy.transformer_gmm.modeling_transformer_gmm import OptimusTransformerGMMPolicy

POLICIES = {
    "optimus_transformer_gmm": (OptimusTransformerGMMConfig, OptimusTransformerGMMPolicy),
    "optimus_bc_mlp": (OptimusBCMLPConfig, OptimusBCMLPPolicy),
    "optimus_bc_rnn": (OptimusBCRNNConfig, OptimusBCRNNPolicy),
    "optimus_bet": (OptimusBeTConfig, OptimusBeTPolicy),
}
ACTION_DIM = 7


def input_features(cameras: int = 2, image_size: int = 84) -> dict[str, PolicyFeature]:
    features = {
        f"observation.images.{name}": PolicyFeature(FeatureType.VISUAL, (3, image_size, image_size))
        for name in ("front", "wrist")[:cameras]
    }
    features["observation.state"] = PolicyFeature(FeatureType.STATE, (9,))
    features["observation.environment_state"] = PolicyFeature(FeatureType.ENV, (14,))
    return features


def make_policy(kind: str = "optimus_transformer_gmm", cameras: int = 2, **overrides):
    config_class, policy_class = POLICIES[kind]
    config = config_class(
        device="cpu",
        input_features=input_features(cameras),
        output_features={"action": PolicyFeature(FeatureType.ACTION, (ACTION_DIM,))},
        **overrides,
    )
    return policy_class(config)


def random_gmm_params(batch: int = 6, modes: int = 5, seed: int = 0) -> GMMParams:
    """A mixture with spread-out means and scales, as a trained head might give."""
    generator = torch.Generator().manual_seed(seed)
    return GMMParams(
        means=torch.rand(batch, modes, ACTION_DIM, generator=generator) * 2 - 1,
        scales=torch.rand(batch, modes, ACTION_DIM, generator=generator) + 0.05,
        logits=torch.randn(batch, modes, generator=generator),
    )


def training_batch(policy, batch_size: int = 4, seed: int = 0) -> dict[str, torch.Tensor]:
    """Random inputs shaped as LeRobot delivers them for this policy's delta indices."""
    generator = torch.Generator().manual_seed(seed)
    config = policy.config
    steps = len(config.observation_delta_indices or [0])
    batch = {}
    for key, feature in config.input_features.items():
        shape = (
            (batch_size, steps, *feature.shape)
            if config.observation_delta_indices
            else (batch_size, *feature.shape)
        )
        batch[key] = torch.rand(shape, generator=generator)
    if config.action_delta_indices is None:  # the current frame's label only
        batch["action"] = torch.rand(batch_size, ACTION_DIM, generator=generator) * 1.6 - 0.8
        return batch
    actions = len(config.action_delta_indices)
    batch["action"] = torch.rand(batch_size, actions, ACTION_DIM, generator=generator) * 1.6 - 0.8
    batch["action_is_pad"] = torch.zeros(batch_size, actions, dtype=torch.bool)
    return batch


def lowdim_rollout_policy(kind: str, **overrides):
    """A fresh ``lowdim`` policy in eval mode and one observation frame for it.

    BeT's k-means centres are spread over the action box (a dataset would fit them).
    """
    torch.manual_seed(0)
    policy = make_policy(kind, preset="lowdim", **overrides).eval()
    if kind == "optimus_bet":
        policy.bin_centres.copy_(torch.rand_like(policy.bin_centres) * 2 - 1)
    frame = {
        k: v[:, 0] if v.dim() > 2 and policy.config.observation_delta_indices else v
        for k, v in training_batch(policy, batch_size=1).items()
        if k.startswith("observation")
    }
    return policy, frame


def assert_same_rollout(reference, policy, frames, seed: int, **tolerance) -> None:
    """``policy`` acts as ``reference`` does, step by step, from a reset on ``frames``.

    Both sample with the global generator reseeded to ``seed`` before each step.
    """
    for model in (reference, policy):
        model.reset()
    for frame in frames:
        torch.manual_seed(seed)
        expected = reference.select_action(frame)
        torch.manual_seed(seed)
        torch.testing.assert_close(policy.select_action(frame), expected, **tolerance)


def fold_drifted_weights(policy) -> None:
    """One round for a policy with an EMA: move every training weight off the average,
    fold the moved weights in, and switch to eval mode, which swaps the averages in."""
    policy.train()
    with torch.no_grad():
        for parameter in policy.parameters():
            parameter.add_(0.01)
    policy.update()
    policy.eval()


@pytest.fixture(autouse=True)
def _two_threads():
    torch.set_num_threads(2)


@pytest.fixture(scope="session")
def tamp_dataset(tmp_path_factory):
    """Three TAMP demos of Stack, state only; two are validation episodes, so one can be
    evaluated on and the other selected on (test_selection)."""
    from optimus_tamp.datagen.config import DatagenConfig
    from optimus_tamp.datagen.generate import generate

    out = tmp_path_factory.mktemp("tamp") / "stack"
    config = DatagenConfig(
        "Optimus/Stack-v0", num_demos=3, out=out, seed=5, camera_names=(), validation_fraction=0.5
    )
    generate(config)
    return out


@pytest.fixture(scope="session")
def trained_run(tamp_dataset, tmp_path_factory):
    """A lowdim Transformer-GMM with a weight EMA, trained for two steps and saved after
    each: it rolls out, mostly fails, and its run offers four checkpoints to select from."""
    from optimus_policy.train import TrainConfig, train

    run = tmp_path_factory.mktemp("train") / "run"
    config = TrainConfig(
        out=run,
        dataset=tamp_dataset,
        preset="lowdim",
        steps=2,
        save_freq=1,
        num_workers=0,
        policy_options={"ema_decay": 0.9},
    )
    assert train(config).step == 2
    return run


def relative_rms(got: torch.Tensor, want: torch.Tensor) -> float:
    """``got``'s RMS distance from ``want``, relative to ``want``'s RMS."""
    return float((got - want).pow(2).mean().sqrt() / want.pow(2).mean().sqrt())
