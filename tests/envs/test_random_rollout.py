"""200 random steps per id: finite observations, no object sinking into the table or floor."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import optimus_envs
from optimus_envs.scene.layout import TABLE, TABLE_TOP_Z

# Random actions press objects into the table with the arm's full joint torque (6 mm seen)
# and knock them off the table onto the floor (18 mm on impact, MuJoCo's default soft
# contact): transient penetrations, not tunnelling. Passing through a 4 cm block or a
# 3 cm platform would exceed this bound.
MAX_PENETRATION = 0.025


def _deepest_scene_contact(env) -> tuple[float, str]:
    """The deepest contact between an object and the static scene (table, platforms, bins,
    floor: geoms of the world body)."""
    model, data, index = env.model, env.data, env.index
    object_geoms = np.concatenate(index.object_geoms)
    deepest = (0.0, "")
    for contact in data.contact[: data.ncon]:
        with_scene = (model.geom_bodyid[contact.geom] == 0).any()
        if with_scene and np.isin(contact.geom, object_geoms).any() and contact.dist < deepest[0]:
            names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in contact.geom]
            deepest = (float(contact.dist), " / ".join(str(n) for n in names))
    return deepest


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
        depth, pair = _deepest_scene_contact(e)
        assert depth > -MAX_PENETRATION, f"{pair} penetrate by {-depth * 1000:.1f} mm"
        for obj in e.oracle().objects:
            x, y, z = obj.pose.position
            lowest = z - obj.geometry.vertical_extent(obj.pose.rotation_matrix())[0]
            # Not tunnelled through the top... (the lowest point, not the origin: a basket's
            # origin is at its base, which a push sinks a millimetre or two into the top)
            if abs(x - cx) < hx and abs(y - cy) < hy:
                assert lowest > TABLE_TOP_Z - MAX_PENETRATION, f"{obj.name} is under the top"
            assert lowest > -MAX_PENETRATION, f"{obj.name} fell through the floor"  # ...or floor.
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
