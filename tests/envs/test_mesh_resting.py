"""A library object rests on a support in any pose, judged physically."""

import gymnasium as gym
import mujoco
import numpy as np

from optimus_envs.tasks.pick_place import START_PLATFORM, TARGET_PLATFORM
from optimus_envs.tasks.predicates import rests_on


def _settle(env, steps: int = 400) -> None:
    for _ in range(steps):
        mujoco.mj_step(env.model, env.data)
    mujoco.mj_fwdPosition(env.model, env.data)


def test_a_mesh_object_rests_where_it_stands_and_not_in_the_air():
    env = gym.make("Optimus/PickPlace-1-v0", obs_type="state").unwrapped
    env.reset(seed=0)
    model, data, index = env.model, env.data, env.index
    assert rests_on(model, data, index, "object", START_PLATFORM.name)
    assert not rests_on(model, data, index, "object", TARGET_PLATFORM.name)
    assert not env.is_success()

    address = index.object_qpos[0]
    x, y, _ = TARGET_PLATFORM.center
    data.qpos[address : address + 3] = [x, y, TARGET_PLATFORM.top_z + 0.002]
    data.qvel[index.object_dof[0] : index.object_dof[0] + 6] = 0.0
    _settle(env)
    assert rests_on(model, data, index, "object", TARGET_PLATFORM.name)
    assert env.is_success()

    # Lying on its side still counts ("anywhere on the target platform").
    half_turn = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0])
    data.qpos[address : address + 3] = [x, y, TARGET_PLATFORM.top_z + 0.06]
    data.qpos[address + 3 : address + 7] = half_turn
    _settle(env, 800)
    assert rests_on(model, data, index, "object", TARGET_PLATFORM.name)

    # Held in the air above the platform: not resting.
    data.qpos[address + 2] = TARGET_PLATFORM.top_z + 0.1
    mujoco.mj_fwdPosition(model, data)
    assert not rests_on(model, data, index, "object", TARGET_PLATFORM.name)
    env.close()
