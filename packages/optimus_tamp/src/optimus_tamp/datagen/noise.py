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
0.05 on the same scales). The gripper command is never perturbed: it is binary, and a
flipped bit would drop the object rather than nudge it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Mixed into the episode seed so the noise stream is independent of the scene's.
_NOISE_STREAM = 0x4E6F6973


@dataclass(frozen=True)
class ActionNoise:
    """Gaussian noise on the arm part of an action; ``std=0`` leaves actions untouched."""

    std: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.std) and 0.0 <= self.std <= 0.5):
            raise ValueError(
                f"The action noise std must be in [0, 0.5] (normalised action units), "
                f"got {self.std}. 0.05 is the usual choice; 0 records clean demos."
            )

    def generator(self, episode_seed: int) -> np.random.Generator:
        """The episode's own noise stream: the same seed gives the same noise."""
        return np.random.default_rng([int(episode_seed), _NOISE_STREAM])

    def perturb(self, action: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """``action`` with noise on every dimension but the last (the gripper), clipped to
        the action space's [-1, 1]."""
        if self.std == 0.0:
            return action
        noisy = action.astype(np.float64).copy()
        noisy[:-1] += rng.normal(0.0, self.std, size=noisy.shape[0] - 1)
        return np.clip(noisy, -1.0, 1.0).astype(action.dtype)
