"""Optimus environments: MuJoCo Gymnasium tasks with a Franka Panda.

Importing this package registers ``Optimus/<Task>-v0`` ids with Gymnasium and, when
``MUJOCO_GL`` is unset, selects headless EGL rendering (MuJoCo reads it when first
imported, so a warning says when that already happened).
"""

import os
import sys
import warnings

if "MUJOCO_GL" not in os.environ:
    if "mujoco" in sys.modules:
        warnings.warn(
            "mujoco was imported before optimus_envs with MUJOCO_GL unset, so it may have "
            "picked a windowed GL backend; set MUJOCO_GL=egl or import optimus_envs first.",
            stacklevel=2,
        )
    os.environ["MUJOCO_GL"] = "egl"

from optimus_envs.assets.panda_files import MissingAssetError, panda_urdf_path
from optimus_envs.env import OptimusEnv, PhysicsDivergedError
from optimus_envs.episode import EpisodeObserver, EpisodeRun, GripperChanges, run_episode
from optimus_envs.errors import (
    InvalidInputError,
    OptimusEnvError,
    UnknownNameError,
    exit_on_user_error,
)
from optimus_envs.registration import (
    ENV_IDS,
    UnknownEnvIdError,
    make,
    recommended_plan_budget,
    register_envs,
)
from optimus_envs.world_state import WorldState

register_envs()

__all__ = [
    "ENV_IDS",
    "EpisodeObserver",
    "EpisodeRun",
    "GripperChanges",
    "InvalidInputError",
    "MissingAssetError",
    "OptimusEnv",
    "OptimusEnvError",
    "PhysicsDivergedError",
    "UnknownEnvIdError",
    "UnknownNameError",
    "WorldState",
    "exit_on_user_error",
    "make",
    "panda_urdf_path",
    "recommended_plan_budget",
    "run_episode",
]
__version__ = "0.1.0"
