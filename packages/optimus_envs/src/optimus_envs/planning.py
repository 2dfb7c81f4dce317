"""The planner's interface to an Optimus env: the one module planners import from.

A task-and-motion planner needs the privileged world state (:class:`WorldState`), a
private collision scene (:class:`CollisionWorld`), the gripper's geometry and timing, the
controller's action scales and reference, and a signal that the env switched to another
MuJoCo model (a new object variant or receptacle size). This module gathers them, so a
planner never reaches into the env's controllers, robot model or scene builder, and those
may change without breaking it. ``optimus_tamp`` imports only the package root
(``optimus_envs``: ids, errors, the episode loop and dataset schema) and this module; an
import-linter contract checks it in CI.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from optimus_envs.collision_world import CollisionWorld, Contact
from optimus_envs.control.gripper import closing_steps
from optimus_envs.errors import NotAnOptimusEnvError
from optimus_envs.robot.panda import FINGER_BODIES, FINGER_OPEN, HAND_BODY, TCP_BODY
from optimus_envs.world_state import (
    BoxGeometry,
    Fact,
    MeshGeometry,
    MovableObject,
    ObjectGeometry,
    Pose,
    RobotState,
    Surface,
    WorldState,
)

__all__ = [
    "FINGER_BODIES",
    "FINGER_OPEN",
    "HAND_BODY",
    "TCP_BODY",
    "ActionScales",
    "BoxGeometry",
    "CollisionWorld",
    "Contact",
    "Fact",
    "MeshGeometry",
    "MovableObject",
    "ObjectGeometry",
    "PlanningEnv",
    "Pose",
    "RobotState",
    "Surface",
    "WorldState",
    "closing_steps",
    "planning_env",
]


@dataclass(frozen=True)
class ActionScales:
    """What one unit of action moves, for an expert that converts a plan into actions.

    ``ee_delta_pose``: ``max_translation`` metres and ``max_rotation`` radians (axis-angle
    norm) per step at action 1. ``joint_delta_position``: ``max_joint_step`` radians per
    joint per step at action 1. The fields of the other mode are None.
    """

    control_mode: str
    max_translation: float | None = None
    max_rotation: float | None = None
    max_joint_step: np.ndarray | None = None


@runtime_checkable
class PlanningEnv(Protocol):
    """What an env offers planners (``OptimusEnv`` implements it)."""

    control_mode: str
    np_random: np.random.Generator

    def oracle(self) -> WorldState:
        """The privileged world state now."""
        ...

    def collision_world(self) -> CollisionWorld:
        """A private copy of the scene at the current configuration."""
        ...

    def control_reference(self) -> np.ndarray:
        """What the next action's delta is applied to (a 4x4 pose or seven joints)."""
        ...

    def action_scales(self) -> ActionScales:
        """The controller's scales from action units to motion."""
        ...

    def tcp_position(self) -> np.ndarray:
        """The TCP's world position (float64), now."""
        ...

    def is_success(self) -> bool:
        """Whether the task's goal holds physically now."""
        ...

    @property
    def model_token(self) -> int:
        """Changes whenever the env switches MuJoCo models; a planner holding a
        :class:`CollisionWorld` of the old model must take a new one."""
        ...


def planning_env(env: gym.Env | Any) -> PlanningEnv:
    """The :class:`PlanningEnv` under ``env``'s wrappers; raise if it is not an Optimus env."""
    base = env.unwrapped if isinstance(env, gym.Env) else env
    if not isinstance(base, PlanningEnv):
        missing = [
            name
            for name in ("oracle", "collision_world", "control_reference", "action_scales")
            if not hasattr(base, name)
        ]
        raise NotAnOptimusEnvError(
            f"A planner needs an Optimus env (optimus_envs.make('Optimus/...')); "
            f"{type(base).__name__} lacks {', '.join(missing) or 'the PlanningEnv interface'}."
        )
    return base
