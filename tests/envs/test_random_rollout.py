"""200 random steps per id: finite observations, no object under the table or through it."""

import gymnasium as gym
import numpy as np
import pytest

import optimus_envs
from optimus_envs.scene.layout import TABLE, TABLE_TOP_Z


@pytest.mark.parametrize("env_id", optimus_envs.ENV_IDS)
def test_random_rollout_stays_physical(env_id):
    env = gym.make(env_id, obs_type="state")
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    e = env.unwrapped
    (cx, cy, _), (hx, hy, _) = TABLE.center, TABLE.half_extents
    for _ in range(200):
        obs, _reward, terminated, truncated, _info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs["agent_pos"])) and np.all(
            np.isfinite(obs["environment_state"])
        )
        assert obs in env.observation_space
        for obj in e.oracle().objects:
            x, y, z = obj.pose.position
            over_table = abs(x - cx) < hx and abs(y - cy) < hy
            lowest = z - np.abs(obj.pose.rotation_matrix()[2]) @ obj.geometry.half_extents
            if over_table:  # No tunnelling into the table top...
                assert lowest > TABLE_TOP_Z - 0.005, f"{obj.name} sank into the table"
            assert lowest > -0.005, f"{obj.name} fell through the floor"  # ...or the floor.
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
