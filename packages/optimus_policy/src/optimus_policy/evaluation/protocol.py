"""The paper's evaluation protocol as a library call: :func:`evaluate` an :class:`EvalConfig`.

Resets the env (the one the dataset was generated in, with the same kwargs) to the
initial simulator states of the dataset's validation episodes, rolls the policy out once
per seed, and summarises the success rate with a 95% interval over seeds, the per-action
latency, and the failed episodes by reason (``optimus_envs.outcome``). Baselines (the
root CLI's TAMP expert, ``optimus eval --expert``) run from the same states beside it,
each through its own :class:`Baseline`, since this package never depends on the planner.

Acting overrides (``gripper_vote``, ``most_likely_mode``, ``no_ema``, the CPU plans'
precisions) change how the checkpoint acts without retraining it
(:mod:`optimus_policy.acting`); without them the protocol is the paper's. A policy
without cameras acts on one CPU thread (``evaluation.threads``). ``workers`` spreads the
episodes over processes with the same results (``evaluation.workers``). ``skip`` starts
after the first validation problems; a checkpoint that ``optimus-select`` picked is
refused on the problems it was picked on (:func:`check_not_selected_on`).

The rollouts need the simulator (``optimus-policy[sim]``), which only
:mod:`optimus_policy.sim` imports.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol

from optimus_policy.acting import ActingOverrides
from optimus_policy.checkpoints import (
    AVERAGING_RECORD,
    load_policy,
    pretrained_dir,
    selection_record,
)
from optimus_policy.episodes import EpisodeResult, RolloutJob
from optimus_policy.errors import CheckpointError, ConfigError
from optimus_policy.evaluation.compatibility import check_policy_fits_env
from optimus_policy.evaluation.problems import Problem, dataset_env_kwargs, validation_problems
from optimus_policy.evaluation.report import Summary, markdown, summarise
from optimus_policy.evaluation.threads import rollout_threads
from optimus_policy.evaluation.workers import RunnerSpec, run_jobs

CPU_DTYPES = ("float32", "bfloat16")


@dataclass
class EvalConfig:
    """What to evaluate, on which problems, and how (``optimus-eval``'s flags)."""

    dataset: Path  # the dataset the policy was trained on; its validation episodes are scored
    policy: Path | None = None  # a checkpoint, a pretrained_model or a run; None: baselines only
    env: str | None = None  # if given, checked against the dataset's env id
    episodes: int = 50  # validation problems
    skip: int = 0  # start after this many validation problems
    seeds: int = 3
    seed: int = 0  # the first seed
    gripper_vote: bool = False  # decide the gripper by the whole predicted distribution
    most_likely_mode: bool = False  # act with the highest-weight mode instead of sampling one
    no_ema: bool = False  # a policy trained with ema_decay acts with its training weights
    cpu_encoder_dtype: str | None = None  # the packed CPU camera trunks' precision
    cpu_transformer_dtype: str | None = None  # the packed CPU transformer's precision
    videos: bool = False  # an mp4 of every first-seed episode, under out/videos
    device: str | None = None  # the policy's device (default: the checkpoint's)
    workers: int = 1  # processes to spread the episodes over (same results)
    out: Path = Path("outputs/eval")  # where the videos go (eval.json is the caller's)

    def __post_init__(self) -> None:
        self.dataset = Path(self.dataset)
        self.policy = None if self.policy is None else Path(self.policy)
        self.out = Path(self.out)
        if self.workers < 1:
            raise ConfigError(f"--workers must be at least 1, got {self.workers}.")
        if self.seeds < 1:
            raise ConfigError(f"--seeds must be at least 1, got {self.seeds}.")
        if self.episodes < 1 or self.skip < 0:
            raise ConfigError(
                f"Need at least one problem and skip >= 0, got {self.episodes} and "
                f"{self.skip}; pass --episodes 1 or more and --skip 0 or more."
            )
        for name in ("cpu_encoder_dtype", "cpu_transformer_dtype"):
            value = getattr(self, name)
            if value is not None and value not in CPU_DTYPES:
                raise ConfigError(
                    f"{name} must be float32 or bfloat16, got {value!r}; or None to keep "
                    "the checkpoint's."
                )

    @property
    def seed_list(self) -> list[int]:
        return list(range(self.seed, self.seed + self.seeds))

    @property
    def overrides(self) -> ActingOverrides:
        return ActingOverrides(
            self.gripper_vote,
            self.most_likely_mode,
            self.no_ema,
            self.cpu_encoder_dtype,
            self.cpu_transformer_dtype,
        )


class Baseline(Protocol):
    """Another agent rolled out on the same problems beside the policy, such as the root
    CLI's TAMP expert (``optimus_cli.expert.TampExpertBaseline``)."""

    name: str  # its row in the table
    video_name: str  # its videos' file-name prefix

    def runner_spec(self, env_id: str, env_kwargs: dict, render: bool) -> RunnerSpec:
        """How to build it on the dataset's env (a picklable spec, for the workers)."""
        ...


@dataclass
class PolicyEvaluation:
    """How the policy acted, and what each of its episodes did."""

    checkpoint: Path  # the pretrained directory it was loaded from
    policy_type: str
    selected_from: dict | None  # optimus-select's record, if it picked this checkpoint
    gripper_vote: bool
    most_likely_mode: bool
    ema_decay: float | None  # None: acting with the training weights
    cpu_encoder_dtype: str | None  # None: no packed CPU camera trunk ran
    cpu_transformer_dtype: str | None  # None: no packed CPU transformer ran
    torch_threads: int  # intra-op threads per rollout process
    episodes: list[EpisodeResult] = field(default_factory=list)


@dataclass
class EvalResult:
    """One evaluation: a summary per agent (the policy's first, then each baseline's)."""

    env_id: str
    dataset: Path
    problems: list[int]  # the validation episodes rolled out, in order
    skip: int
    seeds: list[int]
    workers: int
    summaries: list[Summary]
    videos: list[str]
    policy: PolicyEvaluation | None = None  # None: baselines only

    @property
    def table(self) -> str:
        """The markdown table of the summaries, and the failures by reason."""
        return markdown(self.summaries)

    def as_json(self) -> dict[str, Any]:
        """The ``eval.json`` layout."""
        report: dict[str, Any] = {
            "env_id": self.env_id,
            "dataset": str(self.dataset),
            "episodes": len(self.problems),
            "skip": self.skip,
            "seeds": self.seeds,
            "summaries": [asdict(s) for s in self.summaries],
            "videos": self.videos,
            "workers": self.workers,
        }
        if self.policy is not None:
            p = self.policy
            report |= {
                "torch_threads": p.torch_threads,
                "policy": str(p.checkpoint),
                "selected_from": p.selected_from,
                "gripper_vote": p.gripper_vote,
                "most_likely_mode": p.most_likely_mode,
                "ema_decay": p.ema_decay,
                "cpu_encoder_dtype": p.cpu_encoder_dtype,
                "cpu_transformer_dtype": p.cpu_transformer_dtype,
                "episode_results": [
                    {
                        "episode": r.episode_index,
                        "seed": r.seed,
                        "success": r.success,
                        "steps": r.steps,
                        "failure": r.failure,
                        "gripper_changes": r.gripper_changes,
                        "opens_away_from_support": r.opens_away_from_support,
                    }
                    for r in p.episodes
                ],
            }
        return report | {"table": self.table}

    def write(self, path: Path) -> Path:
        """Write :meth:`as_json` to ``path`` (``eval.json``), making its directory."""
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.as_json(), indent=2))
        return path


def check_not_selected_on(checkpoint: Path, dataset: Path, problems: list[Problem]) -> dict | None:
    """Refuse to score a checkpoint that ``optimus-select`` picked on any of ``problems``.

    A checkpoint picked as the best on some problems scores high on them by construction,
    so that score would overstate it. Returns the selection record (None if not selected).
    """
    selected = selection_record(checkpoint)
    if selected is None or Path(selected["dataset"]) != Path(dataset).resolve():
        return selected
    reused = sorted({p.episode_index for p in problems} & set(selected["selection_episodes"]))
    if reused:
        raise CheckpointError(
            f"{checkpoint} was selected on validation episodes {reused} of {dataset}, which "
            "this evaluation would score it on too, overstating it. Pass --skip past them, "
            "or select on later episodes (optimus-select --skip, the default leaves the "
            "first 50 to optimus-eval)."
        )
    return selected


def evaluate(config: EvalConfig, baselines: tuple[Baseline, ...] = ()) -> EvalResult:
    """Roll the policy (if any) and each baseline out on the config's problems and seeds."""
    if config.policy is None and not baselines:
        raise ConfigError(
            "Nothing to evaluate: set the policy (--policy) or pass a baseline "
            "(optimus eval --expert)."
        )
    env_id, env_kwargs = dataset_env_kwargs(config.dataset)
    if config.env is not None and config.env != env_id:
        raise ConfigError(
            f"{config.dataset} was generated in {env_id}, not {config.env}; drop --env or "
            "pass the dataset of that env."
        )
    problems = validation_problems(config.dataset, config.episodes, skip=config.skip)
    seeds = config.seed_list
    jobs = [
        RolloutJob(
            problem.episode_index, seed, problem.sim_state, config.videos and seed == seeds[0]
        )
        for seed in seeds
        for problem in problems
    ]
    result = EvalResult(
        env_id=env_id,
        dataset=config.dataset,
        problems=[p.episode_index for p in problems],
        skip=config.skip,
        seeds=seeds,
        workers=config.workers,
        summaries=[],
        videos=[],
    )
    videos = config.out / "videos"
    if config.policy is not None:
        from optimus_policy.sim.envs import write_videos

        summary, result.policy = _evaluate_policy(config, env_id, env_kwargs, problems, jobs)
        result.videos += write_videos(result.policy.episodes, videos, result.policy.policy_type)
        result.summaries.append(summary)
    for baseline in baselines:
        from optimus_policy.sim.envs import write_videos

        spec = baseline.runner_spec(env_id, env_kwargs, config.videos)
        # A baseline is no torch policy: one thread per worker leaves the cores to the others.
        episodes = run_jobs(spec, jobs, config.workers, 1, baseline.name)
        result.videos += write_videos(episodes, videos, baseline.video_name)
        result.summaries.append(summarise(baseline.name, episodes))
    return result


def _evaluate_policy(
    config: EvalConfig,
    env_id: str,
    env_kwargs: dict,
    problems: list[Problem],
    jobs: list[RolloutJob],
) -> tuple[Summary, PolicyEvaluation]:
    from optimus_policy.sim.envs import make_env
    from optimus_policy.sim.runners import PolicyRunner, PolicyRunnerSpec

    assert config.policy is not None
    checkpoint = pretrained_dir(config.policy)
    selected = check_not_selected_on(checkpoint, config.dataset, problems)
    overrides = config.overrides
    loaded = load_policy(config.policy, config.device, overrides)
    policy_config = loaded.config
    env = make_env(env_id, env_kwargs, config.videos)
    check_policy_fits_env(policy_config.input_features, env.observation_space, env_id)
    spec = PolicyRunnerSpec(
        config.policy, config.device, overrides, env_id, env_kwargs, config.videos
    )
    local = PolicyRunner(loaded, env)
    has_cameras = bool(policy_config.camera_keys)
    with rollout_threads(policy_config.device, has_cameras) as threads:
        threads = max(1, threads // config.workers)
        episodes = run_jobs(spec, jobs, config.workers, threads, "policy", local)
    env.close()
    # Only CPU rollouts of camera policies run the packed trunk whose precision this is.
    on_cpu = str(policy_config.device).startswith("cpu")
    cpu_trunk_dtype = policy_config.cpu_encoder_dtype if has_cameras and on_cpu else None
    uses_plan = policy_config.uses_observation_transformer and policy_config.pack_cpu_transformer
    cpu_transformer_dtype = policy_config.cpu_transformer_dtype if uses_plan and on_cpu else None
    variant = ", all steps" if getattr(policy_config, "supervise_all_steps", False) else ""
    variant += ", gripper vote" if config.gripper_vote else ""
    variant += ", most likely mode" if policy_config.most_likely_mode else ""
    if policy_config.ema_decay is not None:
        ema = policy_config.act_with_ema
        variant += f", EMA {policy_config.ema_decay:g}" if ema else ", no EMA"
    if cpu_trunk_dtype not in (None, "float32"):
        variant += f", {cpu_trunk_dtype} CPU trunk"
    if cpu_transformer_dtype not in (None, "float32"):
        variant += f", {cpu_transformer_dtype} CPU transformer"
    averaged = checkpoint / AVERAGING_RECORD
    if averaged.is_file():  # written by optimus-average
        variant += f", {len(json.loads(averaged.read_text()))} checkpoints averaged"
    if selected is not None:
        variant += f", selected at step {selected['step']}"
    summary = summarise(f"{policy_config.type} ({policy_config.preset}{variant})", episodes)
    evaluation = PolicyEvaluation(
        checkpoint=checkpoint,
        policy_type=policy_config.type,
        selected_from=selected,
        gripper_vote=config.gripper_vote,
        most_likely_mode=policy_config.most_likely_mode,
        ema_decay=policy_config.ema_decay if policy_config.act_with_ema else None,
        cpu_encoder_dtype=cpu_trunk_dtype,
        cpu_transformer_dtype=cpu_transformer_dtype,
        torch_threads=threads,
        episodes=episodes,
    )
    return summary, evaluation
