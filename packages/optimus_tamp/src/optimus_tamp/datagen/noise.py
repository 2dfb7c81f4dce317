"""Action noise injected while the expert runs (DART-style), so demos show corrections.

A TAMP expert replayed open-loop visits one thin tube of states per plan, and a policy
trained on it has never seen what to do a few millimetres off that tube; its own small
errors then compound (the closed loop of an imitation policy leaves the data within a few
steps). Laskey et al.'s DART fixes this by perturbing the *executed* action while
recording the expert's *clean* one. Our expert's action is the delta from the
controller's reference to the next planned pose, so after a perturbed step its next
label steers back onto the plan: the dataset then holds states off the plan paired with
the actions that correct them.

The noise is zero-mean Gaussian on the arm dimensions, in normalised action units (so
``std=0.05`` is 2.5 mm and 25 mrad per step in ``ee_delta_pose``; MimicGen injects the same
0.05 on the same scales). In ``ee_delta_pose`` the rotation can have its own, smaller
``rotation_std``: 50 mrad of rotation noise per step throws the TCP centimetres off the
plan (the IK's joint jumps outrun the servos), while 5 mm of translation noise costs the
expert far less. The gripper command is never perturbed: it is binary, and a flipped bit
would drop the object rather than nudge it.

Why translation noise matters beyond coverage: an observation history lets a policy
predict the next action by copying the last displacement (the "copycat" shortcut of
behaviour cloning from histories). With noise, the last displacement carries the last
step's noise while the label undoes it, so copying is wrong by about sqrt(5) x std per
dimension and the policy has to read the target off the state instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimus_tamp.errors import InvalidInputError

# Mixed into the episode seed so the noise stream is independent of the scene's.
_NOISE_STREAM = 0x4E6F6973


@dataclass(frozen=True)
class ActionNoise:
    """Gaussian noise on the arm part of an action; ``std=0`` leaves actions untouched."""

    std: float = 0.0
    # For the rotation dims (3:6) of a 7-dim ee_delta_pose action; None = ``std``.
    rotation_std: float | None = None

    def __post_init__(self) -> None:
        for name, value in (("std", self.std), ("rotation std", self.rotation_std)):
            if value is not None and not (np.isfinite(value) and 0.0 <= value <= 0.5):
                raise InvalidInputError(
                    f"The action noise {name} must be in [0, 0.5] (normalised action "
                    f"units), got {value}. 0.05 is the usual choice; 0 records clean demos."
                )

    @property
    def enabled(self) -> bool:
        return self.std > 0 or bool(self.rotation_std)

    def generator(self, episode_seed: int) -> np.random.Generator:
        """The episode's own noise stream: the same seed gives the same noise."""
        return np.random.default_rng([int(episode_seed), _NOISE_STREAM])

    def perturb(self, action: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """``action`` with noise on every dimension but the last (the gripper), clipped to
        the action space's [-1, 1]."""
        if not self.enabled:
            return action
        stds = np.full(action.shape[0] - 1, self.std)
        if self.rotation_std is not None and action.shape[0] == 7:  # ee_delta_pose
            stds[3:6] = self.rotation_std
        noisy = action.astype(np.float64).copy()
        noisy[:-1] += rng.normal(0.0, 1.0, size=stds.shape) * stds
        return np.clip(noisy, -1.0, 1.0).astype(action.dtype)
