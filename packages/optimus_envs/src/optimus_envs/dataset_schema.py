"""The layout of an Optimus LeRobot dataset: one definition for its writer and its readers.

``optimus-datagen`` (optimus_tamp) writes datasets with :func:`dataset_features` and
:func:`frame_dict`; the data-quality report, the HDF5 export, training splits and the
evaluation's held-out problems read them through the names here. ``docs/datagen.md``
documents every key, and ``tests/datagen/test_dataset_schema.py`` checks a generated
dataset against this module.

Per frame:

- ``observation.state``: the env's ``agent_pos`` (:data:`AGENT_POS_NAMES`), float32.
- ``observation.environment_state``: per object its position and quaternion, float32
  (:func:`environment_state_names`); privileged, for state-based policies.
- ``observation.images.<camera>``: 84x84 RGB video per camera (absent when state-only).
- ``action``: the expert's command, the training label (:data:`EE_ACTION_NAMES` or
  :data:`JOINT_ACTION_NAMES`).
- ``executed_action``: what the env was stepped with; it differs from ``action`` when
  data generation injects action noise. Top-level, so no policy maps it to an input.
- ``sim_state``: the env's full simulator state (float64, exact) before the action, for
  restoring and re-rendering any frame; top-level for the same reason.

Per episode (extra columns of ``meta/episodes``, :class:`EpisodeColumns`): the seed, the
train/validation split, the env id and kwargs that reproduce the episode, and the plan's
statistics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym

ROBOT_TYPE = "franka_panda"
STATE_KEY = "observation.state"
ENVIRONMENT_STATE_KEY = "observation.environment_state"
IMAGE_KEY_PREFIX = "observation.images."
ACTION_KEY = "action"
EXECUTED_ACTION_KEY = "executed_action"
SIM_STATE_KEY = "sim_state"
TASK_KEY = "task"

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
POSE_COMPONENTS = ("x", "y", "z", "qw", "qx", "qy", "qz")
TCP_RELATIVE_COMPONENTS = ("x", "y", "z")

#: ``gen/split`` values.
TRAIN_SPLIT = "train"
VALIDATION_SPLIT = "validation"


@dataclass(frozen=True)
class EpisodeColumns:
    """The ``gen/*`` columns data generation adds to ``meta/episodes``."""

    seed: str = "gen/seed"  # int: the episode's env reset seed
    split: str = "gen/split"  # "train" or "validation"
    env_id: str = "gen/env_id"  # the Optimus id the episode ran in
    env_kwargs: str = "gen/env_kwargs"  # JSON kwargs that rebuild that env
    datagen_seed: str = "gen/datagen_seed"  # the generator's --seed
    plan_time_s: str = "gen/plan_time_s"  # float: planning wall time, replans included
    plan_cost: str = "gen/plan_cost"  # float: the plan's cost
    replans: str = "gen/replans"  # int: replans during execution
    skeleton: str = "gen/skeleton"  # JSON list of the plan's action names
    path_length_m: str = "gen/path_length_m"  # float: the TCP's path length (m)


EPISODE_COLUMNS = EpisodeColumns()


def image_key(camera: str) -> str:
    """The feature key of ``camera``'s images."""
    return f"{IMAGE_KEY_PREFIX}{camera}"


def environment_state_names(
    object_names: list[str], tcp_relative: bool, scene_parameter_names: tuple[str, ...] = ()
) -> list[str]:
    """The names of ``observation.environment_state``'s entries, in order: each object's
    pose, then (with ``tcp_relative``) each object's offset from the TCP, then the
    episode's scene parameters (a receptacle's sizes), if the task has any."""
    names = [f"{o}_{c}" for o in object_names for c in POSE_COMPONENTS]
    if tcp_relative:
        names += [f"{o}_{c}_from_tcp" for o in object_names for c in TCP_RELATIVE_COMPONENTS]
    return names + list(scene_parameter_names)


def action_names(control_mode: str) -> list[str]:
    """The names of the action's entries in ``control_mode``."""
    return EE_ACTION_NAMES if control_mode == "ee_delta_pose" else JOINT_ACTION_NAMES


def dataset_features(env: gym.Env) -> dict[str, dict[str, Any]]:
    """LeRobot's ``features`` for a dataset of ``env``'s episodes."""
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
    state_names = environment_state_names(
        [o.name for o in base.task.objects],
        base.tcp_relative_state,
        base.task.scene_parameter_names,
    )
    actions = action_names(base.control_mode)
    features |= {
        STATE_KEY: {"dtype": "float32", "shape": (9,), "names": AGENT_POS_NAMES},
        ENVIRONMENT_STATE_KEY: {
            "dtype": "float32",
            "shape": (len(state_names),),
            "names": state_names,
        },
        ACTION_KEY: {"dtype": "float32", "shape": (len(actions),), "names": actions},
        EXECUTED_ACTION_KEY: {"dtype": "float32", "shape": (len(actions),), "names": actions},
        SIM_STATE_KEY: {"dtype": "float64", "shape": (base.sim_state_size,), "names": None},
    }
    return features


def frame_dict(
    observation: dict[str, Any], action, executed_action, sim_state, task: str
) -> dict[str, Any]:
    """One frame for ``LeRobotDataset.add_frame`` from an env observation."""
    frame = {image_key(camera): image for camera, image in observation.get("pixels", {}).items()}
    frame[STATE_KEY] = observation["agent_pos"]
    frame[ENVIRONMENT_STATE_KEY] = observation["environment_state"].astype("float32")
    frame[ACTION_KEY] = action
    frame[EXECUTED_ACTION_KEY] = executed_action
    frame[SIM_STATE_KEY] = sim_state
    frame[TASK_KEY] = task
    return frame
