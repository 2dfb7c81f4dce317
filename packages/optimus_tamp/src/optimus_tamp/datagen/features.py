"""LeRobot feature definitions for an Optimus env.

``sim_state`` is a top-level key on purpose: policies map only ``observation.*`` keys to
inputs, so the full simulator state (float64, exact) rides along for restoring and
re-rendering any frame without ever becoming a policy input. ``executed_action`` is
top-level for the same reason: it is what the env was stepped with, which differs from
the ``action`` label when data generation injects action noise.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

AGENT_POS_NAMES = [
    "eef_x",
    "eef_y",
    "eef_z",
    "eef_qw",
    "eef_qx",
    "eef_qy",
    "eef_qz",
    "finger_left",
    "finger_right",
]
EE_ACTION_NAMES = ["dx", "dy", "dz", "drx", "dry", "drz", "gripper"]
JOINT_ACTION_NAMES = [f"dq{i}" for i in range(1, 8)] + ["gripper"]
SIM_STATE_KEY = "sim_state"
EXECUTED_ACTION_KEY = "executed_action"
ROBOT_TYPE = "franka_panda"


def image_key(camera: str) -> str:
    return f"observation.images.{camera}"


def lerobot_features(env: gym.Env) -> dict[str, dict[str, Any]]:
    base = env.unwrapped
    height, width = base.image_size
    cameras = base.camera_names if "pixels" in env.observation_space.spaces else ()
    features: dict[str, dict[str, Any]] = {
        image_key(camera): {
            "dtype": "video",
            "shape": (height, width, 3),
            "names": ["height", "width", "channels"],
        }
        for camera in cameras
    }
    objects = [o.name for o in base.task.objects]
    state_names = [f"{o}_{c}" for o in objects for c in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    if base.tcp_relative_state:
        state_names += [f"{o}_{c}_from_tcp" for o in objects for c in ("x", "y", "z")]
    action_names = EE_ACTION_NAMES if base.control_mode == "ee_delta_pose" else JOINT_ACTION_NAMES
    features |= {
        "observation.state": {"dtype": "float32", "shape": (9,), "names": AGENT_POS_NAMES},
        "observation.environment_state": {
            "dtype": "float32",
            "shape": (len(state_names),),
            "names": state_names,
        },
        "action": {"dtype": "float32", "shape": (len(action_names),), "names": action_names},
        EXECUTED_ACTION_KEY: {
            "dtype": "float32",
            "shape": (len(action_names),),
            "names": action_names,
        },
        SIM_STATE_KEY: {"dtype": "float64", "shape": (base.sim_state_size,), "names": None},
    }
    return features


def frame_dict(
    observation: dict[str, Any], action, executed_action, sim_state, task: str
) -> dict[str, Any]:
    frame = {image_key(camera): image for camera, image in observation.get("pixels", {}).items()}
    frame["observation.state"] = observation["agent_pos"]
    frame["observation.environment_state"] = observation["environment_state"].astype("float32")
    frame["action"] = action
    frame[EXECUTED_ACTION_KEY] = executed_action
    frame[SIM_STATE_KEY] = sim_state
    frame["task"] = task
    return frame
