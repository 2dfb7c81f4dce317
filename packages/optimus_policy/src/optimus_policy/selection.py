"""Checkpoint selection as a library call: :func:`select` of a :class:`SelectConfig` picks a
run's checkpoint by rollouts on validation problems of its own (``optimus-select``).

    from optimus_policy.selection import SelectConfig, select
    result = select(SelectConfig(run=Path("outputs/train/stack"), dataset=Path("data/stack")))
    evaluate(EvalConfig(dataset=Path("data/stack"), policy=result.selected))

Why: a policy's rollout success swings between the checkpoints of one run and between
its EMA and training weights, more than between evaluation seeds
(``benchmarks/policy_success.py --select`` measures it, with each run's candidate table
beside its report). robomimic, on which the OPTIMUS code is built, rolls out every saved
checkpoint and keeps the best; but the best score on the problems it was picked on
overstates what the policy does on new ones.

So this picks on problems that the final score never sees. ``optimus-eval`` scores the
first 50 validation episodes by default; this scores each candidate on ``--episodes``
validation episodes after the first ``--skip`` (50), picks the one with the highest
success, and writes it as an ordinary checkpoint directory, ``RUN/selected``, for
``optimus-eval`` to score on the untouched first 50. ``optimus-eval`` refuses to score a
selected checkpoint on any episode it was selected on, since that number would be biased.

Candidates are the run's numbered checkpoints from ``--from-step`` on; a run trained with
an EMA (``ema_decay``) gives two per checkpoint, acting with the average and with the
training weights. Ties go to the later step (more training, and checkpoint averaging
showed late weights agree more), then to the EMA. Each candidate's result is saved under
``RUN/selection/candidates/`` with everything it depends on (the weights' hash, the
problems, the seeds, the episode limit), so a killed selection resumes where it stopped
and a changed run is scored again.

``RUN/selected`` mirrors a LeRobot checkpoint: ``pretrained_model/`` (the chosen files,
hard-linked where the filesystem allows, with ``act_with_ema`` set for the chosen
weights, and ``selected_from.json`` recording the choice) and
``training_state/training_step.json``. ``RUN/selection/selection.{json,md,png}`` hold
every candidate's score (the PNG needs matplotlib).
"""

from __future__ import annotations

import json
import shutil
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from optimus_policy.checkpoints import (
    SELECTION_RECORD,
    STEP_FILE,
    WEIGHTS,
    checkpoint_info,
    copy_checkpoint,
    pretrained_dir,
    run_checkpoints,
    weights_hash,
)
from optimus_policy.errors import ConfigError
from optimus_policy.evaluation import EvalConfig, evaluate


@dataclass(frozen=True)
class Candidate:
    """One way to act from a run: a saved checkpoint, with its EMA or its training weights."""

    checkpoint: Path  # RUN/checkpoints/STEP
    step: int
    weights: str  # "ema" or "training"
    has_ema: bool  # whether the run was trained with one (ema_decay)

    @property
    def name(self) -> str:
        return f"{self.step:06d}_{self.weights}"


@dataclass(frozen=True)
class SelectionProblems:
    """The validation episodes a selection scores on, and with which rollout seeds."""

    dataset: Path
    episodes: int
    skip: int
    seeds: tuple[int, ...]
    max_episode_steps: int  # the env's limit: a changed limit changes every score


@dataclass(frozen=True)
class CandidateScore:
    candidate: Candidate
    success_mean: float
    success_per_seed: list[float]
    episode_indices: list[int]
    failures: dict[str, int]

    def as_json(self) -> dict:
        saved = {k: v for k, v in asdict(self).items() if k != "candidate"}
        step, weights = self.candidate.step, self.candidate.weights
        return {
            "checkpoint": str(self.candidate.checkpoint),
            "step": step,
            "weights": weights,
        } | saved


def candidates(run: Path, from_step: int = 0, weights: str = "both") -> list[Candidate]:
    """The run's checkpoints at or after ``from_step``, once per set of weights to try."""
    if weights not in ("both", *WEIGHTS):
        raise ConfigError(f"weights must be 'both', 'ema' or 'training', got {weights!r}.")
    found = []
    for checkpoint in run_checkpoints(run):
        step = int(checkpoint.name)
        if step < from_step:
            continue
        has_ema = checkpoint_info(checkpoint).has_ema
        if weights == "ema" and not has_ema:
            raise ConfigError(
                f"{checkpoint} was trained without an EMA of its weights; select with "
                "--weights training (or both)."
            )
        kinds = WEIGHTS if has_ema else ("training",)
        found += [
            Candidate(checkpoint, step, kind, has_ema)
            for kind in kinds
            if weights in ("both", kind)
        ]
    if not found:
        raise ConfigError(
            f"{run} has no checkpoints at or after step {from_step}; lower --from-step."
        )
    return found


def episode_limit(dataset: Path) -> int:
    """The episode limit of the env ``dataset`` was generated in."""
    from optimus_policy.evaluation.problems import dataset_env_kwargs
    from optimus_policy.sim.envs import episode_limit as env_episode_limit

    return env_episode_limit(dataset_env_kwargs(dataset)[0])


def _result_key(candidate: Candidate, problems: SelectionProblems) -> dict:
    return {
        "weights_sha256": weights_hash(pretrained_dir(candidate.checkpoint)),
        "weights": candidate.weights,
        "dataset": str(problems.dataset.resolve()),
        "episodes": problems.episodes,
        "skip": problems.skip,
        "seeds": list(problems.seeds),
        "max_episode_steps": problems.max_episode_steps,
    }


def score(
    candidate: Candidate,
    problems: SelectionProblems,
    results_dir: Path,
    device: str | None = None,
    workers: int = 1,
) -> CandidateScore:
    """Roll ``candidate`` out on ``problems`` (:func:`~optimus_policy.evaluation.evaluate`),
    or reuse its saved result."""
    key = _result_key(candidate, problems)
    path = results_dir / f"{candidate.name}.json"
    if path.is_file():
        saved = json.loads(path.read_text())
        if saved["key"] == key:
            names = [f.name for f in fields(CandidateScore) if f.name != "candidate"]
            return CandidateScore(candidate, **{name: saved["score"][name] for name in names})
    config = EvalConfig(
        dataset=problems.dataset,
        policy=pretrained_dir(candidate.checkpoint),
        episodes=problems.episodes,
        skip=problems.skip,
        seed=problems.seeds[0],
        seeds=len(problems.seeds),
        workers=workers,
        device=device,
        no_ema=candidate.weights == "training" and candidate.has_ema,
    )
    evaluation = evaluate(config)
    (summary,) = evaluation.summaries
    assert evaluation.policy is not None
    result = CandidateScore(
        candidate,
        success_mean=summary.success_mean,
        success_per_seed=summary.success_per_seed,
        episode_indices=sorted({r.episode_index for r in evaluation.policy.episodes}),
        failures=summary.failures,
    )
    results_dir.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"key": key, "score": result.as_json()}, indent=2))
    return result


def best(scores: list[CandidateScore]) -> CandidateScore:
    """The highest success; ties to the later step, then to the EMA."""
    if not scores:
        raise ConfigError("No candidates were scored; select from a run with checkpoints.")
    return max(
        scores,
        key=lambda s: (s.success_mean, s.candidate.step, s.candidate.weights == "ema"),
    )


def write_selected(
    chosen: CandidateScore, problems: SelectionProblems, candidates_scored: int, out: Path
) -> Path:
    """Write ``chosen`` as the checkpoint directory ``out``; returns its pretrained_model."""
    source = pretrained_dir(chosen.candidate.checkpoint)
    step_file = chosen.candidate.checkpoint / STEP_FILE
    if out.exists():
        shutil.rmtree(out)
    model = copy_checkpoint(
        source, out / "pretrained_model", act_with_ema=chosen.candidate.weights == "ema"
    )
    (out / "training_state").mkdir()
    shutil.copy2(step_file, out / "training_state" / step_file.name)
    record = {
        "checkpoint": str(chosen.candidate.checkpoint.resolve()),
        "step": chosen.candidate.step,
        "weights": chosen.candidate.weights,
        "dataset": str(problems.dataset.resolve()),
        "selection_episodes": chosen.episode_indices,
        "seeds": list(problems.seeds),
        "success": chosen.success_mean,
        "candidates": candidates_scored,
    }
    (model / SELECTION_RECORD).write_text(json.dumps(record, indent=2))
    return model


def markdown(scores: list[CandidateScore], chosen: CandidateScore, problems: SelectionProblems):
    lines = [
        f"# Checkpoint selection on {problems.episodes} validation problems after the first "
        f"{problems.skip} x {len(problems.seeds)} seed(s)",
        "",
        "| step | weights | success | per seed | most frequent failure |",
        "|---:|---|---:|---|---|",
    ]
    for s in sorted(scores, key=lambda s: (s.candidate.step, s.candidate.weights)):
        mark = "**" if s is chosen else ""
        failure = next(iter(s.failures), "-")
        per_seed = " / ".join(f"{100 * r:.0f}" for r in s.success_per_seed)
        lines.append(
            f"| {mark}{s.candidate.step}{mark} | {mark}{s.candidate.weights}{mark} | "
            f"{mark}{100 * s.success_mean:.1f}%{mark} | {per_seed} | {failure} |"
        )
    lines += ["", f"Selected: step {chosen.candidate.step}, {chosen.candidate.weights} weights."]
    return "\n".join(lines)


def plot(scores: list[CandidateScore], chosen: CandidateScore, path: Path) -> bool:
    """Success against step, a line per set of weights; False without matplotlib."""
    try:
        import matplotlib
    except ImportError:
        return False
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(7, 4))
    for weights in WEIGHTS:
        points = sorted(
            (s.candidate.step, 100 * s.success_mean)
            for s in scores
            if s.candidate.weights == weights
        )
        if points:
            axis.plot(*zip(*points, strict=True), marker="o", label=f"{weights} weights")
    axis.scatter(
        [chosen.candidate.step],
        [100 * chosen.success_mean],
        s=160,
        facecolors="none",
        edgecolors="k",
        label="selected",
        zorder=3,
    )
    axis.set(xlabel="training step", ylabel="success on the selection problems (%)", ylim=(0, 105))
    axis.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return True


@dataclass
class SelectConfig:
    """Which run to select from, on which problems (``optimus-select``'s flags)."""

    run: Path  # a lerobot-train output dir
    dataset: Path  # the dataset it was trained on
    episodes: int = 25  # selection problems
    skip: int = 50  # validation episodes left to evaluation (its episodes); selection uses later
    seeds: int = 1
    seed: int = 0  # the first seed
    from_step: int = 0  # ignore earlier checkpoints
    weights: str = "both"  # "both", "ema" or "training"
    device: str | None = None
    workers: int = 1  # processes per candidate
    out: Path | None = None  # the selected checkpoint directory; None: RUN/selected

    def __post_init__(self) -> None:
        self.run, self.dataset = Path(self.run), Path(self.dataset)
        self.out = None if self.out is None else Path(self.out)
        if self.workers < 1 or self.seeds < 1:
            raise ConfigError(
                f"--workers and --seeds must be at least 1, got {self.workers} and {self.seeds}."
            )
        if self.weights not in ("both", *WEIGHTS):
            raise ConfigError(f"weights must be 'both', 'ema' or 'training', got {self.weights!r}.")
        if self.episodes < 1 or self.skip < 0:
            raise ConfigError(
                f"Need at least one problem and skip >= 0, got {self.episodes} and "
                f"{self.skip}; pass --episodes 1 or more and --skip 0 or more."
            )

    @property
    def selected_dir(self) -> Path:
        return self.out or self.run / "selected"


@dataclass(frozen=True)
class SelectResult:
    """The chosen candidate, every candidate's score, and where they were written."""

    chosen: CandidateScore
    scores: list[CandidateScore]
    selected: Path  # the chosen checkpoint's pretrained_model, for evaluate/optimus-eval
    report_dir: Path  # RUN/selection: selection.json, .md and .png
    table: str  # selection.md
    plotted: bool  # False without matplotlib: no selection.png


def select(config: SelectConfig) -> SelectResult:
    """Score every candidate of ``config.run``, write the selection and the chosen checkpoint."""
    from tqdm import tqdm

    from optimus_policy.evaluation.problems import validation_problems

    run = config.run
    # Fails now, naming the shortfall, rather than after the first candidate's rollouts.
    validation_problems(config.dataset, config.episodes, skip=config.skip)
    seeds = tuple(range(config.seed, config.seed + config.seeds))
    limit = episode_limit(config.dataset)
    problems = SelectionProblems(config.dataset, config.episodes, config.skip, seeds, limit)
    todo = candidates(run, config.from_step, config.weights)
    results_dir = run / "selection" / "candidates"
    scores = [
        score(candidate, problems, results_dir, config.device, config.workers)
        for candidate in tqdm(todo, desc="select", unit="candidate")
    ]
    chosen = best(scores)
    out = config.selected_dir
    write_selected(chosen, problems, len(scores), out)
    report_dir = run / "selection"
    table = markdown(scores, chosen, problems)
    (report_dir / "selection.md").write_text(table + "\n")
    report = {
        "run": str(run.resolve()),
        "problems": {**asdict(problems), "dataset": str(problems.dataset.resolve())},
        "selected": str(out / "pretrained_model"),
        "scores": [s.as_json() for s in scores],
    }
    (report_dir / "selection.json").write_text(json.dumps(report, indent=2))
    plotted = plot(scores, chosen, report_dir / "selection.png")
    return SelectResult(chosen, scores, out / "pretrained_model", report_dir, table, plotted)
