"""Run a LeRobot policy (or the TAMP expert) from given simulator states, timing each action.

The observation path is LeRobot's own: ``preprocess_observation`` (env dict -> policy
keys), the policy's preprocessor (normalisation), ``select_action``, and the
postprocessor. The per-action latency covers all of it. Every episode also records why
it failed, when it did (``optimus_envs.outcome``: never grasped, dropped, ...), and how
often the commanded gripper changed between open and closed: the TAMP expert changes it
twice per block it moves, and a policy that changes it far more often is deciding to
let go and re-grasp mid-task. Of those changes, the opens that came while the fingers
pinched an object away from its goal support are counted too: each is a let-go short of
the goal (or a near one, when the fingers close again before the object slips out).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import torch


@dataclass
class EpisodeResult:
    episode_index: int
    seed: int
    success: bool
    steps: int
    action_latencies_s: list[float] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)
    # None on success; e.g. "never grasped cube_1" (optimus_envs.outcome.OutcomeTracker).
    failure: str | None = None
    # Actions whose gripper command (the last dimension, > 0 closes) differs from the one
    # before; the gripper starts open.
    gripper_changes: int = 0
    # Of those, the opens while the fingers pinched an object that was not over its goal
    # support (OutcomeTracker.holds_away_from_support).
    opens_away_from_support: int = 0


class GripperChanges:
    """Counts changes of the commanded gripper between open and closed (it starts open)."""

    def __init__(self) -> None:
        self.closed = False
        self.count = 0

    def observe(self, action: np.ndarray) -> bool:
        """Counts ``action``'s gripper command; returns whether it opens a closed gripper."""
        closed = bool(action[-1] > 0)
        opens = self.closed and not closed
        self.count += closed != self.closed
        self.closed = closed
        return opens


def run_policy_episode(
    env,
    policy,
    preprocessor,
    postprocessor,
    sim_state,
    seed,
    episode_index,
    record_video: bool = False,
) -> EpisodeResult:
    from lerobot.envs.utils import preprocess_observation

    from optimus_envs.outcome import OutcomeTracker

    torch.manual_seed(seed)
    observation, _ = env.reset(options={"sim_state": sim_state})
    policy.reset()
    outcome = OutcomeTracker(env.unwrapped)
    outcome.observe()
    result = EpisodeResult(episode_index, seed, False, 0)
    gripper = GripperChanges()
    if record_video:
        result.frames.append(env.render())
    while True:
        started = time.perf_counter()
        batch = preprocessor(preprocess_observation(observation))
        action = postprocessor(policy.select_action(batch))
        action = action[0].to(torch.float32).numpy()
        result.action_latencies_s.append(time.perf_counter() - started)
        if gripper.observe(action) and outcome.holds_away_from_support():
            result.opens_away_from_support += 1
        observation, _, terminated, truncated, info = env.step(action)
        outcome.observe()
        result.steps += 1
        if record_video:
            result.frames.append(env.render())
        if terminated or truncated:
            result.success = bool(info["is_success"])
            result.failure = None if result.success else outcome.outcome().failure
            result.gripper_changes = gripper.count
            return result


def run_expert_episode(
    expert, sim_state, seed, episode_index, record_video: bool = False
) -> EpisodeResult:
    """The TAMP expert from the same state; its latency is plan time plus control, per action.

    An expert that cannot plan (or runs out of replans) fails the episode, with the failure
    ``"expert gave up"``.
    """
    from optimus_envs.outcome import OutcomeTracker
    from optimus_tamp.execution.expert import ExpertFailure

    expert.reset(seed=seed, options={"sim_state": sim_state})
    outcome = OutcomeTracker(expert.unwrapped)
    outcome.observe()
    result = EpisodeResult(episode_index, seed, False, 0)
    gripper = GripperChanges()
    if record_video:
        result.frames.append(expert.render())
    info: dict = {"is_success": False}
    try:
        while True:
            action = expert.expert_action()
            if gripper.observe(action) and outcome.holds_away_from_support():
                result.opens_away_from_support += 1
            _, _, terminated, truncated, info = expert.step(action)
            outcome.observe()
            result.steps += 1
            if record_video:
                result.frames.append(expert.render())
            if terminated or truncated:
                break
    except ExpertFailure:
        info = {"is_success": False}
        result.failure = "expert gave up"
    stats = expert.expert_info()
    per_action = (stats["plan_time_s"] + stats["compute_time_s"]) / max(result.steps, 1)
    result.success = bool(info["is_success"])
    result.gripper_changes = gripper.count
    if not result.success and result.failure is None:
        result.failure = outcome.outcome().failure
    result.action_latencies_s = [per_action] * max(result.steps, 1)
    return result
