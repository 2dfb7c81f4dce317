import gymnasium as gym
import pytest

from optimus_tamp.planner.scene import PlanningScene


@pytest.fixture
def stack_env():
    env = gym.make("Optimus/Stack-v0", obs_type="state")
    env.reset(seed=0)
    yield env.unwrapped
    env.close()


@pytest.fixture
def scene(stack_env):
    return PlanningScene(stack_env.oracle(), stack_env.collision_world())
