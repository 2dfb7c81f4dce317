"""The TAMP expert as an evaluation baseline: ``optimus eval --expert`` and the benchmarks.

The paper compares the policy with the TAMP expert on the same held-out problems. The
policy package never depends on the planner, so the expert's side of that comparison
lives here, where both are installed: :class:`TampExpertBaseline` plugs into
:func:`optimus_policy.evaluation.evaluate` as a baseline, and its episodes run on the
same episode runner (``optimus_envs.episode.run_episode``) with the same failure analysis
(:class:`optimus_policy.sim.episodes.FailureAnalysis`) as the policy's.

The expert plans once per episode and replans when its execution drifts; its latency per
action is that planning time plus its control computation, divided by its actions. An
expert that cannot plan (or runs out of replans) fails the episode with the failure
``"expert gave up"``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from optimus_envs.episode import run_episode
from optimus_policy.episodes import EpisodeResult, RolloutJob
from optimus_policy.sim.envs import make_env
from optimus_policy.sim.episodes import FailureAnalysis
from optimus_tamp.execution.expert import ExpertFailure, TampExpert

NAME = "TAMP expert"
GAVE_UP = "expert gave up"


@dataclass(frozen=True)
class ExpertRunnerSpec:
    """What a worker needs to build the TAMP expert on a state-only env (picklable)."""

    env_id: str
    env_kwargs: dict = field(default_factory=dict)
    render: bool = False

    def build(self) -> ExpertRunner:
        return ExpertRunner(TampExpert(make_env(self.env_id, self.env_kwargs, self.render)))


@dataclass
class ExpertRunner:
    """The TAMP expert and its env, rolling out one job after another."""

    expert: TampExpert

    def run(self, job: RolloutJob) -> EpisodeResult:
        analysis = FailureAnalysis()
        run = run_episode(
            self.expert,
            lambda observation: self.expert.expert_action(),
            seed=job.seed,
            options={"sim_state": job.sim_state},
            render=job.record_video,
            observers=[analysis],
            stop_on=(ExpertFailure,),
        )
        stats = self.expert.expert_info()
        per_action = (stats["plan_time_s"] + stats["compute_time_s"]) / max(run.steps, 1)
        # An ExpertFailure ended it, or the final state says why it failed (if it did).
        gave_up = run.error is not None
        failure = GAVE_UP if gave_up else (None if run.success else analysis.failure())
        return EpisodeResult(
            job.episode_index,
            job.seed,
            run.success,
            run.steps,
            action_latencies_s=[per_action] * max(run.steps, 1),
            frames=run.frames,
            failure=failure,
            gripper_changes=run.gripper_changes,
            opens_away_from_support=analysis.opens_away_from_support,
        )

    def close(self) -> None:
        self.expert.close()


@dataclass(frozen=True)
class TampExpertBaseline:
    """The TAMP expert as a :class:`optimus_policy.evaluation.Baseline`.

    It plans on the true state, so it runs on the dataset's env with state observations
    only, whatever cameras the policy's dataset recorded.
    """

    name: str = NAME
    video_name: str = "tamp_expert"

    def runner_spec(self, env_id: str, env_kwargs: dict, render: bool) -> ExpertRunnerSpec:
        state_kwargs = dict(env_kwargs, obs_type="state")
        state_kwargs.pop("camera_names", None)
        state_kwargs.pop("image_size", None)
        return ExpertRunnerSpec(env_id, state_kwargs, render)
