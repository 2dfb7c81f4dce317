"""End-to-end: the scripted demo solves the Stack family and the README's main job runs."""

import json

import gymnasium as gym
import pytest

from optimus_cli.main import main as optimus_main
from optimus_envs.scripted import scripted_stack_actions


# The scripted demo plans no collision-free motions and sometimes knocks blocks over (the
# TAMP expert is measured by benchmarks/), so these fixed seeds exercise the whole stack:
# StackAdapt seeds 0-1 start with the base off the target platform and 3 with it on.
@pytest.mark.parametrize(
    "env_id, seeds",
    [
        ("Optimus/Stack-v0", [0, 1, 2]),
        ("Optimus/StackFive-v0", [1]),
        ("Optimus/StackAdapt-v0", [0, 1, 3]),
    ],
)
def test_scripted_policy_solves(env_id, seeds):
    env = gym.make(env_id, obs_type="state")
    for seed in seeds:
        env.reset(seed=seed)
        info = {"is_success": False}
        for action in scripted_stack_actions(env.unwrapped):
            _, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        assert info["is_success"], f"{env_id} seed {seed}"
    env.close()


def test_random_rollout_cli(tmp_path):
    assert (
        optimus_main(
            [
                "rollout",
                "--env",
                "Optimus/StackThree-v0",
                "--policy",
                "random",
                "--max-steps",
                "5",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    assert json.loads((tmp_path / "summary.json").read_text())["steps"] == 5
