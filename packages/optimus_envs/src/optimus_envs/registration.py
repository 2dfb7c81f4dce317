"""Register every Optimus environment with Gymnasium under the ``Optimus/`` namespace."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

NAMESPACE = "Optimus"


@dataclass(frozen=True)
class EnvRegistration:
    """One registered id: entry point, fixed kwargs and episode limit."""

    name: str
    entry_point: str
    max_episode_steps: int
    kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def env_id(self) -> str:
        return f"{NAMESPACE}/{self.name}-v0"


_PICK_PLACE = "optimus_envs.envs.pick_place:PickPlaceEnv"
_MULTI_PICK_PLACE = "optimus_envs.envs.pick_place:MultiPickPlaceEnv"

# Episode limits: 1.5x the longest TAMP-expert demonstration over 200 episodes of
# benchmarks/tamp_success.py (119, 268, 522, 689 and 244 steps), rounded up to 10. The
# PickPlace family's come from 50 episodes (PickPlace-1/19/72, Two: 112, 127, 129, 385
# steps) or 30 (Three, Four, Bins: 622, 572, 592), replans included.
REGISTRATIONS: tuple[EnvRegistration, ...] = (
    EnvRegistration("Stack", "optimus_envs.envs.stack:StackEnv", 180, {"num_blocks": 2}),
    EnvRegistration("StackThree", "optimus_envs.envs.stack:StackEnv", 410, {"num_blocks": 3}),
    EnvRegistration("StackFour", "optimus_envs.envs.stack:StackEnv", 790, {"num_blocks": 4}),
    EnvRegistration("StackFive", "optimus_envs.envs.stack:StackEnv", 1040, {"num_blocks": 5}),
    EnvRegistration("StackAdapt", "optimus_envs.envs.stack:StackAdaptEnv", 370, {"num_blocks": 2}),
    EnvRegistration("PickPlace-1", _PICK_PLACE, 170, {"object_set": "1"}),
    EnvRegistration("PickPlace-19", _PICK_PLACE, 200, {"object_set": "19"}),
    EnvRegistration("PickPlace-72", _PICK_PLACE, 200, {"object_set": "72"}),
    EnvRegistration("PickPlaceTwo", _MULTI_PICK_PLACE, 580, {"num_objects": 2}),
    EnvRegistration("PickPlaceThree", _MULTI_PICK_PLACE, 940, {"num_objects": 3}),
    EnvRegistration("PickPlaceFour", _MULTI_PICK_PLACE, 860, {"num_objects": 4}),
    EnvRegistration("PickPlaceBins", "optimus_envs.envs.pick_place:PickPlaceBinsEnv", 890),
)

ENV_IDS: tuple[str, ...] = tuple(r.env_id for r in REGISTRATIONS)


class UnknownEnvIdError(gym.error.NameNotFound, ValueError):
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


def make(env_id: str, **kwargs: Any) -> gym.Env:
    """``gymnasium.make`` that names every valid id when ``env_id`` is unknown."""
    if env_id not in ENV_IDS:
        valid = "\n  ".join(ENV_IDS)
        raise UnknownEnvIdError(f"Unknown environment id {env_id!r}. Valid ids:\n  {valid}")
    return gym.make(env_id, **kwargs)
