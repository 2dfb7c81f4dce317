"""Optimus environments: MuJoCo Gymnasium tasks with a Franka Panda.

Importing this package registers ``Optimus/<Task>-v0`` ids with Gymnasium and, when
``MUJOCO_GL`` is unset, selects headless EGL rendering (it must be chosen before MuJoCo is
first imported).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from optimus_envs.assets.panda_files import MissingAssetError, panda_urdf_path
from optimus_envs.env import OptimusEnv, PhysicsDivergedError
from optimus_envs.registration import ENV_IDS, UnknownEnvIdError, make, register_envs
from optimus_envs.world_state import WorldState

register_envs()

__all__ = [
    "ENV_IDS",
    "MissingAssetError",
    "OptimusEnv",
    "PhysicsDivergedError",
    "UnknownEnvIdError",
    "WorldState",
    "make",
    "panda_urdf_path",
]
__version__ = "0.1.0"
