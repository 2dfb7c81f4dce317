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


def static_contacts(base, penetration: float = 1e-3) -> set[str]:
    """The fixed scene geoms (table, platforms, walls, rungs, pedestal) that a robot geom
    penetrates by more than ``penetration`` now, in the live simulation.

    The planner checks its own collision copy; this reads MuJoCo's real contacts, so an
    executed path that grazes the scene shows here whatever the planner believed.
    """
    model, data = base.model, base.data
    robot = set(base.index.robot_geoms.tolist())
    hits = set()
    for k in range(data.ncon):
        contact = data.contact[k]
        a, b = int(contact.geom[0]), int(contact.geom[1])
        if contact.dist > -penetration or (a in robot) == (b in robot):
            continue
        other = b if a in robot else a
        if model.geom_bodyid[other] == 0:  # the world body: the static scene
            hits.add(model.geom(other).name)
    return hits


def run_expert_checking_contacts(expert, seed: int, max_steps: int | None = None):
    """Run the expert from ``seed``; return (success, steps, the static geoms the robot
    touched at any control step)."""
    expert.reset(seed=seed)
    touched: set[str] = set()
    steps = 0
    while max_steps is None or steps < max_steps:
        _, _, terminated, truncated, info = expert.step(expert.expert_action())
        steps += 1
        touched |= static_contacts(expert.unwrapped)
        if terminated or truncated:
            return bool(info["is_success"]), steps, touched
    return False, steps, touched
