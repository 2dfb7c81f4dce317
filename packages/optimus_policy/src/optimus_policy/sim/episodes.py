"""A policy's evaluation episode, on the one episode runner of ``optimus_envs.episode``.

The observation path is LeRobot's own: ``preprocess_observation`` (env dict -> policy
keys), the policy's preprocessor (normalisation), ``select_action``, and the
postprocessor; the per-action latency (``run_episode``'s time per ``act``) covers all of
it. :class:`FailureAnalysis` is the observer every agent's episode carries, the TAMP
expert's in the root CLI included, so that all are diagnosed by one standard: why an
episode failed (``optimus_envs.outcome``: never grasped, dropped, ...), and how many of
the gripper's opens came while the fingers pinched an object away from its goal support.
Each such open is a let-go short of the goal (or a near one, when the fingers close again
before the object slips out); the TAMP expert makes none.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
import torch
from lerobot.envs.utils import preprocess_observation

from optimus_envs.episode import EpisodeObserver, GripperChanges, run_episode
from optimus_envs.outcome import OutcomeTracker
from optimus_policy.episodes import EpisodeResult, RolloutJob

if TYPE_CHECKING:
    from optimus_policy.checkpoints import LoadedPolicy


class FailureAnalysis(EpisodeObserver):
    """Tracks an episode's grasps, to name why it failed and to count the opens of the
    gripper while it pinches an object away from that object's goal support."""

    def __init__(self) -> None:
        self.tracker: OutcomeTracker | None = None
        self.gripper = GripperChanges()
        self.opens_away_from_support = 0

    def on_reset(self, env: gym.Env, observation: dict[str, Any]) -> None:
        self.tracker = OutcomeTracker(env.unwrapped)
        self.tracker.observe()
        self.gripper = GripperChanges()
        self.opens_away_from_support = 0

    def on_action(self, action: np.ndarray) -> None:
        # The grasp as of the last step: the command about to open acts on it.
        assert self.tracker is not None
        if self.gripper.observe(action) and self.tracker.holds_away_from_support():
            self.opens_away_from_support += 1

    def on_step(self, observation: dict[str, Any], info: dict[str, Any]) -> None:
        assert self.tracker is not None
        self.tracker.observe()

    def failure(self) -> str | None:
        """Why the episode, as it stands, fails (``OutcomeTracker.outcome``); None if not."""
        assert self.tracker is not None
        return self.tracker.outcome().failure


class PolicyAgent(EpisodeObserver):
    """A loaded policy as ``run_episode``'s ``act(observation) -> action``; as an observer
    it forgets the policy's window at every reset."""

    def __init__(self, loaded: LoadedPolicy) -> None:
        self.loaded = loaded

    def on_reset(self, env: gym.Env, observation: dict[str, Any]) -> None:
        self.loaded.policy.reset()

    def __call__(self, observation: dict[str, Any]) -> np.ndarray:
        batch = self.loaded.preprocessor(preprocess_observation(observation))
        action = self.loaded.postprocessor(self.loaded.policy.select_action(batch))
        return action[0].to(torch.float32).numpy()


def run_policy_episode(env: gym.Env, loaded: LoadedPolicy, job: RolloutJob) -> EpisodeResult:
    """Roll ``loaded`` out from ``job``'s state, sampling with torch seeded to its seed."""
    torch.manual_seed(job.seed)
    agent, analysis = PolicyAgent(loaded), FailureAnalysis()
    run = run_episode(
        env,
        agent,
        options={"sim_state": job.sim_state},
        render=job.record_video,
        observers=[agent, analysis],
    )
    return EpisodeResult(
        job.episode_index,
        job.seed,
        run.success,
        run.steps,
        action_latencies_s=run.act_seconds,
        frames=run.frames,
        failure=None if run.success else analysis.failure(),
        gripper_changes=run.gripper_changes,
        opens_away_from_support=analysis.opens_away_from_support,
    )
