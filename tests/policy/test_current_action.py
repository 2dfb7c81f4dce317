"""The last-step losses read the current frame's label from LeRobot's row, not a window."""

import pytest
import torch
from lerobot.datasets.factory import resolve_delta_timestamps
from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata
from lerobot.policies.factory import make_pre_post_processors

from .conftest import make_policy, training_batch
from .synthetic import write_dataset

LAST_STEP_KINDS = ["optimus_transformer_gmm", "optimus_bc_mlp"]


@pytest.mark.parametrize("kind", LAST_STEP_KINDS)
def test_a_real_dataset_gives_the_frames_own_label(kind, tmp_path):
    root = write_dataset(tmp_path / "data", episodes=2, length=12)
    meta = LeRobotDatasetMetadata("test/synthetic", root=root)
    policy = make_policy(kind, preset="lowdim")
    assert policy.config.action_delta_indices is None
    windowed = LeRobotDataset(
        "test/synthetic", root=root, delta_timestamps=resolve_delta_timestamps(policy.config, meta)
    )
    plain = LeRobotDataset("test/synthetic", root=root)
    for index in (0, 5, 13):
        assert windowed[index]["action"].shape == (7,)
        torch.testing.assert_close(windowed[index]["action"], plain[index]["action"])
    preprocessor, _ = make_pre_post_processors(policy.config, dataset_stats=meta.stats)
    batch = preprocessor(torch.utils.data.default_collate([windowed[i] for i in range(4)]))
    assert torch.isfinite(policy(batch)[0])


@pytest.mark.parametrize("kind", LAST_STEP_KINDS)
def test_a_label_window_scores_its_last_step(kind):
    policy = make_policy(kind, preset="lowdim").eval()
    batch = training_batch(policy)
    earlier = torch.rand_like(batch["action"])[:, None].expand(-1, 3, -1)
    window = {**batch, "action": torch.cat([earlier, batch["action"][:, None]], 1)}
    torch.testing.assert_close(policy(window)[0], policy(batch)[0])


def test_a_label_of_another_shape_fails_clearly():
    policy = make_policy(preset="lowdim")
    batch = training_batch(policy)
    batch["action"] = batch["action"][:, None, None]
    with pytest.raises(ValueError, match=r"\(batch, action_dim\)"):
        policy(batch)
