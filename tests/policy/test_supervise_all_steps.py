"""``supervise_all_steps``: the Transformer-GMM's opt-in loss on every window position."""

import torch
from lerobot.datasets.factory import resolve_delta_timestamps
from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata
from lerobot.policies.factory import make_pre_post_processors

from optimus_policy.transformer_gmm.configuration_transformer_gmm import OptimusTransformerGMMConfig

from .conftest import make_policy, training_batch
from .synthetic import write_dataset


def _pair():
    """The same weights with the paper's last-token loss and with every step's."""
    torch.manual_seed(0)
    last = make_policy(preset="lowdim").eval()
    every = make_policy(preset="lowdim", supervise_all_steps=True).eval()
    every.load_state_dict(last.state_dict())
    return last, every


def test_the_flag_asks_the_dataset_for_an_action_per_window_step():
    last, every = _pair()
    assert last.config.action_delta_indices is None  # the frame's own label
    assert every.config.action_delta_indices == every.config.observation_delta_indices


def test_with_only_the_last_step_real_it_is_the_paper_loss():
    last, every = _pair()
    batch = training_batch(every)
    batch["action_is_pad"][:, :-1] = True
    paper = {**batch, "action": batch["action"][:, -1:]}
    paper["action_is_pad"] = batch["action_is_pad"][:, -1:]
    torch.testing.assert_close(every(batch)[0], last(paper)[0])


def test_earlier_steps_count_and_padded_ones_do_not():
    _, every = _pair()
    batch = training_batch(every)
    batch["action_is_pad"][:, :3] = True
    base = every(batch)[0]
    padded = {**batch, "action": batch["action"].clone()}
    padded["action"][:, :3] = 0.0
    torch.testing.assert_close(every(padded)[0], base)
    real = {**batch, "action": batch["action"].clone()}
    real["action"][:, 4] = 0.0
    assert not torch.allclose(every(real)[0], base)


def test_a_real_dataset_window_pads_the_episode_start(tmp_path):
    root = write_dataset(tmp_path / "data", episodes=2, length=12)
    meta = LeRobotDatasetMetadata("test/synthetic", root=root)
    config = OptimusTransformerGMMConfig(preset="lowdim", device="cpu", supervise_all_steps=True)
    dataset = LeRobotDataset(
        "test/synthetic", root=root, delta_timestamps=resolve_delta_timestamps(config, meta)
    )
    preprocessor, _ = make_pre_post_processors(config, dataset_stats=meta.stats)
    first = preprocessor(torch.utils.data.default_collate([dataset[0]]))
    assert first["action"].shape == (1, config.context_length, 7)
    assert first["action_is_pad"][0].tolist() == [True] * 7 + [False]
    policy = make_policy(preset="lowdim", supervise_all_steps=True)
    loss, _ = policy(first)
    assert torch.isfinite(loss)
