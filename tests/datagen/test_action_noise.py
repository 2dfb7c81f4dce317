"""Action noise in data generation: executed actions are perturbed, labels correct them."""

import gymnasium as gym
import numpy as np
import pytest

from optimus_tamp.datagen.config import DatagenConfig
from optimus_tamp.datagen.episode import replay_episode, run_expert_episode
from optimus_tamp.datagen.noise import ActionNoise
from optimus_tamp.datagen.records import load_records, save_records
from optimus_tamp.execution.expert import TampExpert

SEED = 4


def test_noise_spares_the_gripper_and_clips():
    noise = ActionNoise(0.3)
    action = np.array([0.95, 0.0, -0.95, 0.0, 0.0, 0.0, 1.0], dtype=np.float32)
    samples = np.stack([noise.perturb(action, noise.generator(s)) for s in range(200)])
    assert samples.dtype == np.float32
    assert np.all(samples[:, -1] == 1.0)
    assert samples.min() >= -1.0 and samples.max() <= 1.0
    assert 0.2 < samples[:, 1].std() < 0.4


def test_rotation_noise_has_its_own_std_in_task_space_only():
    noise = ActionNoise(0.1, rotation_std=0.01)
    task_space = np.stack(
        [noise.perturb(np.zeros(7, np.float32), noise.generator(s)) for s in range(400)]
    )
    assert np.all(np.abs(task_space[:, :3].std(0) - 0.1) < 0.015)
    assert np.all(np.abs(task_space[:, 3:6].std(0) - 0.01) < 0.0015)
    joint_space = np.stack(
        [noise.perturb(np.zeros(8, np.float32), noise.generator(s)) for s in range(400)]
    )
    assert np.all(np.abs(joint_space[:, :7].std(0) - 0.1) < 0.015)
    assert ActionNoise(0.0, rotation_std=0.02).enabled


def test_noise_is_seeded_and_zero_std_is_the_identity():
    noise = ActionNoise(0.05)
    action = np.zeros(7, dtype=np.float32)
    first = noise.perturb(action, noise.generator(SEED))
    assert np.array_equal(first, noise.perturb(action, noise.generator(SEED)))
    assert not np.array_equal(first, noise.perturb(action, noise.generator(SEED + 1)))
    assert ActionNoise(0.0).perturb(action, noise.generator(SEED)) is action


@pytest.mark.parametrize("std", [-0.1, float("nan"), 2.0])
def test_bad_noise_std_fails_loudly(std, tmp_path):
    with pytest.raises(ValueError, match="action noise std"):
        ActionNoise(std)
    with pytest.raises(ValueError, match="action noise std"):
        DatagenConfig("Optimus/Stack-v0", 1, tmp_path / "d", action_noise=std)
    with pytest.raises(ValueError, match="action noise rotation std"):
        DatagenConfig("Optimus/Stack-v0", 1, tmp_path / "d", action_noise_rotation=std)


@pytest.fixture(scope="module")
def episodes():
    expert = TampExpert(gym.make("Optimus/Stack-v0", obs_type="state"))
    clean = run_expert_episode(expert, SEED)
    noisy = run_expert_episode(expert, SEED, ActionNoise(0.05))
    again = run_expert_episode(expert, SEED, ActionNoise(0.05))
    return expert, clean, noisy, again


def test_noisy_episode_succeeds_and_is_reproducible(episodes):
    _, clean, noisy, again = episodes
    assert clean.success and noisy.success and noisy.replans == 0
    assert clean.executed_actions is None
    assert np.array_equal(noisy.executed_actions, again.executed_actions)
    assert np.array_equal(noisy.final_sim_state, again.final_sim_state)
    applied = noisy.executed_actions - noisy.actions
    assert np.all(applied[:, -1] == 0.0)
    assert 0.04 < applied[:, :6].std() < 0.06


def test_labels_undo_the_previous_steps_noise(episodes):
    """The expert aims at the plan from where the noise left the controller, so each clean
    label is the noise-free plan step minus the previous step's translation noise."""
    _, clean, noisy, _ = episodes
    steps = min(clean.length, noisy.length)
    applied = (noisy.executed_actions - noisy.actions)[: steps - 1, :3]
    correction = noisy.actions[1:steps, :3] - clean.actions[1:steps, :3]
    residual = np.abs(correction + applied)
    # The reference is the IK solution's pose, microns off the commanded target.
    assert np.median(residual) < 1e-3, np.median(residual)
    assert np.abs(correction).mean() > 5 * np.median(residual)


def test_replay_steps_with_the_executed_actions(episodes):
    expert, _, noisy, _ = episodes
    frames = list(replay_episode(expert.env, noisy))  # raises if the end state differs
    assert np.array_equal(frames[3].executed_action, noisy.executed_actions[3])
    assert np.array_equal(frames[3].action, noisy.actions[3])


def test_records_keep_both_action_streams(episodes, tmp_path):
    _, clean, noisy, _ = episodes
    save_records([clean, noisy], tmp_path)
    loaded_clean, loaded_noisy = load_records(tmp_path)
    assert loaded_clean.executed_actions is None
    assert np.array_equal(loaded_noisy.actions, noisy.actions)
    assert np.array_equal(loaded_noisy.executed_actions, noisy.executed_actions)
