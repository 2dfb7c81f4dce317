"""Register every Optimus environment with Gymnasium under the ``Optimus/`` namespace."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

from optimus_envs.errors import OptimusEnvError

NAMESPACE = "Optimus"


# An episode may last this many times the longest TAMP-expert demonstration, so that a
# policy whose first place or grasp fails has the time to recover: a retry costs about one
# demonstration. Robomimic gives its Can and Square tasks, whose demonstrations run up to
# about 150 steps, a 400-step horizon; 3x is about the same allowance. The paper gives no
# horizons. (An earlier 1.5x left no room for a retry, so it scored a policy's slow
# recoveries as failures.)
EPISODE_LIMIT_FACTOR = 3.0


@dataclass(frozen=True)
class EnvRegistration:
    """One registered id: entry point, fixed kwargs and the episode limit's basis.

    ``longest_demo_steps`` is the longest TAMP-expert demonstration measured for the task
    (replans included); the episode limit is :data:`EPISODE_LIMIT_FACTOR` times it,
    rounded up to a multiple of 10. ``plan_budget_s`` is the planning budget the task's
    expert needs when it needs more than the solver's default (a shelf's side approaches
    take longer to bind than a table top's); planners and the data generator use it
    unless told otherwise (:func:`recommended_plan_budget`).
    """

    name: str
    entry_point: str
    longest_demo_steps: int
    kwargs: dict[str, Any] = field(default_factory=dict)
    plan_budget_s: float | None = None

    @property
    def env_id(self) -> str:
        return f"{NAMESPACE}/{self.name}-v0"

    @property
    def max_episode_steps(self) -> int:
        return 10 * math.ceil(EPISODE_LIMIT_FACTOR * self.longest_demo_steps / 10)


_PICK_PLACE = "optimus_envs.envs.pick_place:PickPlaceEnv"
_MULTI_PICK_PLACE = "optimus_envs.envs.pick_place:MultiPickPlaceEnv"
_SHELF_PICK = "optimus_envs.envs.shelf:ShelfPickEnv"
_SHELF_RECEPTACLE = "optimus_envs.envs.shelf:ShelfReceptacleEnv"
# benchmarks/tamp_success.py: with the solver's default 5 s, most ShelfPick-1 plans ran out
# of time on a loaded 2-core host (docs/experiments/2026-12-22-shelf-tamp.md).
_SHELF_BUDGET = 15.0

# Longest demonstrations: the Stack family's over 200 episodes of
# benchmarks/tamp_success.py, the PickPlace family's over 50 (PickPlace-1/19/72, Two) or
# 30 (Three, Four, Bins) episodes, the Shelf family's over 100 ShelfPick-1 episodes.
REGISTRATIONS: tuple[EnvRegistration, ...] = (
    EnvRegistration("Stack", "optimus_envs.envs.stack:StackEnv", 119, {"num_blocks": 2}),
    EnvRegistration("StackThree", "optimus_envs.envs.stack:StackEnv", 268, {"num_blocks": 3}),
    EnvRegistration("StackFour", "optimus_envs.envs.stack:StackEnv", 522, {"num_blocks": 4}),
    EnvRegistration("StackFive", "optimus_envs.envs.stack:StackEnv", 689, {"num_blocks": 5}),
    EnvRegistration("StackAdapt", "optimus_envs.envs.stack:StackAdaptEnv", 244, {"num_blocks": 2}),
    EnvRegistration("PickPlace-1", _PICK_PLACE, 112, {"object_set": "1"}),
    EnvRegistration("PickPlace-19", _PICK_PLACE, 127, {"object_set": "19"}),
    EnvRegistration("PickPlace-72", _PICK_PLACE, 129, {"object_set": "72"}),
    EnvRegistration("PickPlaceTwo", _MULTI_PICK_PLACE, 385, {"num_objects": 2}),
    EnvRegistration("PickPlaceThree", _MULTI_PICK_PLACE, 622, {"num_objects": 3}),
    EnvRegistration("PickPlaceFour", _MULTI_PICK_PLACE, 572, {"num_objects": 4}),
    EnvRegistration("PickPlaceBins", "optimus_envs.envs.pick_place:PickPlaceBinsEnv", 592),
    EnvRegistration("ShelfPick-1", _SHELF_PICK, 440, {"object_set": "1"}, _SHELF_BUDGET),
    EnvRegistration("ShelfPick-19", _SHELF_PICK, 440, {"object_set": "19"}, _SHELF_BUDGET),
    EnvRegistration("ShelfPick-72", _SHELF_PICK, 440, {"object_set": "72"}, _SHELF_BUDGET),
    EnvRegistration("ShelfReceptacle", _SHELF_RECEPTACLE, 440, plan_budget_s=_SHELF_BUDGET),
)

ENV_IDS: tuple[str, ...] = tuple(r.env_id for r in REGISTRATIONS)
"""Every registered id, in registration order (``docs/envs.md`` documents each)."""


class UnknownEnvIdError(OptimusEnvError, gym.error.NameNotFound, ValueError):
    """An ``Optimus/...`` id that is not registered."""


def register_envs() -> None:
    """Register all ids; safe to call more than once."""
    for registration in REGISTRATIONS:
        if registration.env_id in gym.registry:
            continue
        gym.register(
            id=registration.env_id,
            entry_point=registration.entry_point,
            max_episode_steps=registration.max_episode_steps,
            kwargs=dict(registration.kwargs),
        )


def recommended_plan_budget(env_id: str) -> float | None:
    """The planning budget (s) a TAMP expert on ``env_id`` should use by default, or None
    for the solver's own default."""
    for registration in REGISTRATIONS:
        if registration.env_id == env_id:
            return registration.plan_budget_s
    return None


def make(env_id: str, **kwargs: Any) -> gym.Env:
    """``gymnasium.make`` that names every valid id when ``env_id`` is unknown."""
    if env_id not in ENV_IDS:
        valid = "\n  ".join(ENV_IDS)
        raise UnknownEnvIdError(f"Unknown environment id {env_id!r}. Valid ids:\n  {valid}")
    return gym.make(env_id, **kwargs)
