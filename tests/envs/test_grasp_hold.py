"""Grasps hold: each block size survives a lift, a shake, wrist turns and a tilt.

MuJoCo's default contacts drop every cube in this test; the finger contact settings in
``optimus_envs.robot.panda`` are what make it pass.
"""

import gymnasium as gym
import numpy as np
import pytest

from optimus_envs.scripted import pick_and_place_waypoints, waypoint_actions

MAX_SLIP = 0.01  # m, block centre in the TCP frame


def _block_in_tcp_frame(env, name):
    e = env.unwrapped
    tcp = np.eye(4)
    tcp[:3, :3] = e.data.xmat[e.index.tcp_body].reshape(3, 3)
    tcp[:3, 3] = e.data.xpos[e.index.tcp_body]
    body = e.index.object_bodies[e.index.object_slot(name)]
    return np.linalg.solve(tcp, np.append(e.data.xpos[body], 1.0))[:3]


def _grasp_and_lift(env, name):
    e = env.unwrapped
    for action in waypoint_actions(e, pick_and_place_waypoints(e.oracle(), name, "table")[:4]):
        env.step(action)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("block, half_extent", [("cube_0", 0.025), ("cube_1", 0.02)])
def test_grasped_block_stays_in_hand(seed, block, half_extent):
    env = gym.make("Optimus/Stack-v0", obs_type="state")
    env.reset(seed=seed)
    e = env.unwrapped
    assert e.model.geom_size[e.index.object_geoms[e.index.object_slot(block)][0]][0] == half_extent
    _grasp_and_lift(env, block)
    assert e.oracle().held_object == block
    start = _block_in_tcp_frame(env, block)
    lifted_z = e.oracle().object(block).pose.position[2]
    assert lifted_z > 0.8 + half_extent + 0.08

    # Shake sideways and up-down at 2 Hz (about 0.6 m/s peaks) for two seconds.
    for k in range(40):
        speed = 0.6 * np.cos(2 * np.pi * 2 * k / 20)
        env.step(np.array([0.0, speed, 0.3 * speed, 0, 0, 0, 1.0]))
    # Turn the wrist +-1.5 rad about the vertical, then tilt 60 degrees.
    for sign in (1, -1, -1, 1):
        for _ in range(5):
            env.step(np.array([0, 0, 0, 0, 0, 0.6 * sign, 1.0]))
    for _ in range(5):
        env.step(np.array([0, 0, 0, 0.42, 0, 0, 1.0]))
    for _ in range(10):
        env.step(np.array([0, 0, 0, 0, 0, 0, 1.0]))

    assert e.oracle().held_object == block
    assert np.linalg.norm(_block_in_tcp_frame(env, block) - start) < MAX_SLIP
    env.close()
