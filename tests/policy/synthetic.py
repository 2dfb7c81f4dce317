"""Tiny LeRobot v3 datasets written with stock LeRobot, for training tests.

Actions are a fixed smooth function of the state, so a policy that learns anything
predicts them well; with ``cameras`` the images carry the same signal.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from lerobot.datasets.lerobot_dataset import LeRobotDataset

ACTION_DIM = 7
STATE_DIM = 9
ENV_DIM = 14


def action_of(state: np.ndarray) -> np.ndarray:
    return np.tanh(
        np.array(
            [state[0] - state[1], state[2], -state[3], 0.5 * state[4], 0.0, 0.0, np.sign(state[5])]
        )
    )


def write_dataset(
    root: Path, episodes: int = 3, length: int = 24, cameras: int = 0, seed: int = 0
) -> Path:
    rng = np.random.default_rng(seed)
    features = {
        "observation.state": {"dtype": "float32", "shape": (STATE_DIM,), "names": None},
        "observation.environment_state": {"dtype": "float32", "shape": (ENV_DIM,), "names": None},
        "action": {"dtype": "float32", "shape": (ACTION_DIM,), "names": None},
    }
    for name in ("front", "wrist")[:cameras]:
        features[f"observation.images.{name}"] = {
            "dtype": "video",
            "shape": (84, 84, 3),
            "names": ["height", "width", "channels"],
        }
    dataset = LeRobotDataset.create(
        "test/synthetic", fps=20, features=features, root=root, use_videos=True
    )
    for _ in range(episodes):
        state = rng.uniform(-1, 1, STATE_DIM)
        for _ in range(length):
            state = np.clip(state + rng.normal(0, 0.1, STATE_DIM), -1, 1)
            frame = {
                "observation.state": state.astype(np.float32),
                "observation.environment_state": rng.uniform(-1, 1, ENV_DIM).astype(np.float32),
                "action": action_of(state).astype(np.float32),
                "task": "synthetic",
            }
            for name in ("front", "wrist")[:cameras]:
                image = np.zeros((84, 84, 3), np.uint8)
                image[..., 0] = np.uint8(127 + 120 * state[0])
                frame[f"observation.images.{name}"] = image
            dataset.add_frame(frame)
        dataset.save_episode(parallel_encoding=False)
    dataset.finalize()
    return root


def train_lowdim_run(tmp_path: Path, **config) -> Path:
    """Two training steps of the lowdim Transformer-GMM on a fresh 3-episode dataset, on
    the CPU, as the library call ``train(TrainConfig)``; ``config`` adds or replaces fields."""
    from optimus_policy.train import TrainConfig, train

    data = write_dataset(tmp_path / "data", episodes=3, length=16)
    run = tmp_path / "run"
    defaults = {"repo_id": "test/synthetic", "preset": "lowdim", "steps": 2, "num_workers": 0}
    result = train(TrainConfig(out=run, dataset=data, device="cpu", **(defaults | config)))
    assert result.out == run and result.step == config.get("steps", 2)
    return run
