"""The policy leaderboard on Stack: the Transformer-GMM and its baselines vs the TAMP expert.

    uv run python benchmarks/policy_success.py [--steps 40000] [--baseline-steps 10000]
        [--decay-steps N] [--batch-size N] [--lr LR] [--gripper-vote [KIND ...]]
        [--supervise-all-steps] [--average-last N] [--ema-decay D] [--gmm-min-std S]
        [--train-seed N] [--dtype bfloat16] [--run KIND=TRAIN_OUTPUT_DIR ...] [--at-step N]
        [--select N [--select-from-step S]]

1. 1000 TAMP demos of Optimus/Stack-v0 (``optimus-datagen``, state-only for ``lowdim``),
   generated once under ``benchmarks/data/``, with ``--action-noise`` (default 0.1, and
   0.02 on rotations) on the executed actions so the demos show corrections
   (``optimus_tamp.datagen.noise``). ``--tcp-relative-state`` generates (and names) the
   dataset with each cube's position relative to the TCP in ``environment_state`` too.
2. Each policy type trained with ``lerobot-train`` (through ``optimus train``: the train
   episodes, batch 16, the paper's optimiser and schedule) for ``--steps`` (the
   Transformer-GMM) or ``--baseline-steps``; runs live in ``benchmarks/runs/``, a finished
   run is reused and a killed one resumed from its last checkpoint, and a new step count
   continues the longest shorter run of the same recipe (``optimus train --continue-from``)
   in a directory of its own. ``--decay-steps``
   shortens the learning-rate decay (the paper's is 100K steps), ``--batch-size`` and
   ``--lr`` (the peak; it decays to a tenth, as the paper's) change the rest; ``--run
   KIND=DIR`` evaluates an existing training output for that policy type instead (for
   example a resumed run), and the report records its saved training config.
   ``--supervise-all-steps`` adds a second Transformer-GMM, trained with the GMM loss on
   every window position (``supervise_all_steps``) instead of the paper's last one.
   ``--ema-decay`` trains every policy with an exponential moving average of its weights
   (``ema_decay``, common/ema), and ``--gmm-min-std`` raises the floor of the GMM scales
   in training (``gmm_min_std``, the paper's 1e-4); both go into the run names.
   ``--train-seed`` trains another run of the same recipe (LeRobot's ``--seed``, which
   draws the initial weights, the data order and the dropout masks; the default is
   1000), so a success rate can be checked across training runs and not only across
   evaluation seeds; it goes into the run names too. ``--dtype bfloat16`` trains under
   bf16 autocast on the CPU too (``dtype``; faster on a CPU with native bf16, as
   ``train_throughput.py`` measures; the GMM head stays in float32), and goes into the
   names. ``--at-step N`` scores the
   Transformer-GMM's run as it was at step ``N`` (the checkpoint it saved there, every
   5000 steps) instead of its last, without training: one run gives a learning curve.
3. ``optimus-eval`` on 50 held-out validation problems x 3 seeds, and the TAMP expert
   from the same states (unless ``--no-expert``). ``--gripper-vote`` adds a second row
   per policy, evaluated with ``optimus-eval --gripper-vote``; ``--gripper-vote KIND ...``
   only for those types.
   A run with an EMA gets two rows: acting with the average, and with the training
   weights of the same checkpoint (``optimus-eval --no-ema``).
   ``--average-last N`` adds rows for the uniform average of each run's last N saved
   checkpoints (``optimus-average``; they are 5000 steps apart); a run with fewer
   checkpoints gets no such row, and the report lists it under ``averaging_skipped``.
   ``--select N`` adds a row per run for the checkpoint ``optimus-select`` picks (every
   saved one from ``--select-from-step`` on, with its EMA and its training weights) on
   ``N`` validation problems after the ``--episodes`` scored here, one seed; the row
   scores the pick on the usual problems, which the pick never saw, and each run's
   candidate table is copied beside the report (``KIND_selection.{md,json,png}``).
   Each result is saved in its run directory and reused while the checkpoint, problems
   and episode limit stay the same, so a killed leaderboard resumes too.

Writes ``policy_success.{json,md,png}`` to ``--out`` (default ``benchmarks/results/``, the
current report). An experiment writes its own folder, ``--out docs/experiments/runs/NAME``,
committed beside the notebook entry that says why it ran; ``leaderboard.py`` reads both.
Target: the ``lowdim`` Transformer-GMM at >= 95%.
"""

from __future__ import annotations

import argparse
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

from optimus_policy.train import DEFAULT_SEED, TrainConfig, default_num_workers

HERE = Path(__file__).parent
RESULTS, DATA, RUNS = HERE / "results", HERE / "data", HERE / "runs"
POLICIES = ("optimus_transformer_gmm", "optimus_bc_mlp", "optimus_bc_rnn", "optimus_bet")
TARGET = 0.95
SAVE_FREQ = 5000  # checkpoints, so a killed training resumes


@dataclass(frozen=True)
class Recipe:
    """How the benchmark trains: the paper's batch, schedule and loss unless overridden."""

    batch_size: int = 16
    lr: float | None = None  # None: the policy's default, 1e-4
    decay_steps: int | None = None  # None: the policy's default, 100K
    gmm_min_std: float | None = None  # None: the policy's default, 1e-4
    ema_decay: float | None = None  # None: no weight average
    seed: int | None = None  # None: optimus train's default (DEFAULT_SEED)
    # Autocast precision of the update; None: the policy's default (bf16 on CUDA only).
    dtype: str | None = None

    @property
    def suffix(self) -> str:
        """Run-name suffix; empty for the paper's recipe, so old runs are found again."""
        parts = [] if self.batch_size == 16 else [f"b{self.batch_size}"]
        parts += [] if self.lr is None else [f"lr{self.lr:g}"]
        parts += [] if self.decay_steps is None else [f"decay{self.decay_steps}"]
        parts += [] if self.gmm_min_std is None else [f"minstd{self.gmm_min_std:g}"]
        parts += [] if self.ema_decay is None else [f"ema{self.ema_decay:g}"]
        parts += [] if self.seed in (None, DEFAULT_SEED) else [f"seed{self.seed}"]
        parts += [] if self.dtype in (None, "float32") else [self.dtype]
        return "".join(f"_{p}" for p in parts)

    def policy_options(self) -> dict[str, float]:
        """The policy config fields that :class:`TrainConfig` has no field of its own for."""
        options = {} if self.gmm_min_std is None else {"gmm_min_std": self.gmm_min_std}
        return options | ({} if self.ema_decay is None else {"ema_decay": self.ema_decay})


def dataset(
    demos: int,
    preset: str,
    action_noise: float,
    rotation_noise: float | None,
    tcp_relative_state: bool = False,
) -> Path:
    from optimus_tamp.datagen.config import DatagenConfig
    from optimus_tamp.datagen.generate import generate

    cameras = () if preset == "lowdim" else None
    kind = "state" if cameras == () else "cameras"
    name = f"stack_{kind}_{demos}_noise{action_noise:g}"
    name += "" if rotation_noise is None else f"_rot{rotation_noise:g}"
    name += "_tcprel" if tcp_relative_state else ""
    root = (DATA / name).resolve()
    if not (root / "meta" / "info.json").exists():
        config = DatagenConfig(
            "Optimus/Stack-v0",
            demos,
            root,
            workers=2,
            camera_names=cameras,
            action_noise=action_noise,
            action_noise_rotation=rotation_noise,
            tcp_relative_state=tcp_relative_state,
        )
        generate(config)
    return root


def run_name_parts(
    kind: str, root: Path, preset: str, recipe: Recipe, all_steps: bool
) -> tuple[str, str]:
    """A run's name around its step count: runs of one recipe differ only in between."""
    return f"{root.name}_{kind}_{preset}_", recipe.suffix + ("_allsteps" if all_steps else "")


def saved_checkpoint(run: Path, step: int) -> Path:
    """The ``pretrained_model`` that ``run`` saved at ``step``; LeRobot pads the step."""
    from optimus_policy.checkpoints import run_checkpoints

    saved = {int(c.name): c for c in run_checkpoints(run)}
    if step not in saved:
        raise SystemExit(
            f"{run} saved no checkpoint at step {step}; it has {sorted(saved)}. "
            "Give --at-step one of them, or train that far first."
        )
    return saved[step] / "pretrained_model"


def train(
    kind: str,
    root: Path,
    preset: str,
    steps: int,
    recipe: Recipe,
    device: str | None,
    all_steps: bool = False,
) -> Path:
    from optimus_policy.checkpoints import checkpoint_step, last_checkpoint
    from optimus_policy.train import train as train_policy

    head, tail = run_name_parts(kind, root, preset, recipe, all_steps)
    run = (RUNS / f"{head}{steps}{tail}").resolve()
    checkpoint = last_checkpoint(run)
    if checkpoint is not None and checkpoint_step(checkpoint) >= steps:
        return run
    if checkpoint is not None:  # a killed run: go on from its last checkpoint
        train_policy(TrainConfig(out=run, resume=True))
        return run
    if (shorter := longest_shorter_run(head, tail, steps)) is not None:
        print(f"Continuing {shorter.name} to {steps} steps in {run.name}.", flush=True)
        train_policy(TrainConfig(out=run, continue_from=shorter, steps=steps))
        return run
    # One loader worker for lowdim on the CPU leaves the other core to the trainer.
    lowdim_on_cpu = preset == "lowdim" and device in (None, "cpu")
    config = TrainConfig(
        out=run,
        dataset=root,
        repo_id="optimus/Stack-v0",
        policy_type=kind,
        preset=preset,
        steps=steps,
        log_freq=1000,
        save_freq=min(steps, SAVE_FREQ),
        device=device,
        num_workers=1 if lowdim_on_cpu else default_num_workers(),
        batch_size=recipe.batch_size,
        decay_steps=recipe.decay_steps,
        lr=recipe.lr,
        seed=DEFAULT_SEED if recipe.seed is None else recipe.seed,
        dtype=recipe.dtype,
        policy_options=recipe.policy_options()
        | ({"supervise_all_steps": True} if all_steps else {}),
    )
    train_policy(config)  # raises TrainingError, after lerobot-train's log, if it fails
    return run


def evaluate(
    policy: Path | None,
    root: Path,
    episodes: int,
    seeds: int,
    expert: bool,
    device: str | None,
    gripper_vote: bool = False,
    no_ema: bool = False,
) -> list[dict]:
    """The summaries (as saved) of ``policy`` and, with ``expert``, the TAMP expert beside it."""
    from dataclasses import asdict

    from optimus_cli.expert import TampExpertBaseline
    from optimus_policy.evaluation import EvalConfig
    from optimus_policy.evaluation import evaluate as evaluate_policy

    config = EvalConfig(
        dataset=root,
        policy=policy,
        episodes=episodes,
        seeds=seeds,
        device=device,
        gripper_vote=gripper_vote,
        no_ema=no_ema,
    )
    result = evaluate_policy(config, (TampExpertBaseline(),) if expert else ())
    return [asdict(s) for s in result.summaries]


def evaluate_cached(
    run: Path,
    root: Path,
    episodes: int,
    seeds: int,
    device: str | None,
    gripper_vote: bool,
    average_last: int | None = None,
    no_ema: bool = False,
    checkpoint: Path | None = None,
) -> list[dict]:
    """:func:`evaluate` a run, reusing its saved result when nothing it depends on changed.

    A leaderboard takes most of an hour on a 2-core CPU (a failing BC-RNN alone runs 150
    episodes to the full horizon), so each policy's result is saved in its run directory
    as it finishes: a killed leaderboard resumes, and a run evaluated while another still
    trains is not evaluated again. The result is reused only for the same checkpoint
    step, dataset, problems, seeds, gripper mode, averaging, EMA use and episode limit, and
    only if it names its failures' reasons.
    With ``average_last`` the policy is the average of the run's last checkpoints; with
    ``no_ema`` a run trained with an EMA acts with its training weights; ``checkpoint``
    (one of the run's saved ``pretrained_model`` directories) is acted with instead of
    its last, and its result saved apart from the last's; a checkpoint that
    ``optimus-select`` wrote is saved apart again, keyed by what was selected.
    """
    from optimus_policy.checkpoints import selection_record
    from optimus_policy.evaluation.problems import dataset_env_kwargs
    from optimus_policy.sim.envs import episode_limit

    selected = selection_record(checkpoint) if checkpoint else None

    key = {
        "checkpoint_step": training_record(run, checkpoint)["steps"],
        "dataset": str(root),
        "episodes": episodes,
        "seeds": seeds,
        "gripper_vote": gripper_vote,
        "average_last": average_last,
        "no_ema": no_ema,
        "max_episode_steps": episode_limit(dataset_env_kwargs(root)[0]),
        "selected": None
        if selected is None
        else {k: selected[k] for k in ("step", "weights", "selection_episodes", "seeds")},
    }
    name = ("vote" if gripper_vote else "sampled") + (f"_avg{average_last}" if average_last else "")
    name += "_noema" if no_ema else ""
    name += f"_step{key['checkpoint_step']}" if checkpoint else ""
    name += "_selected" if selected else ""
    path = run / "leaderboard_eval" / f"{name}.json"
    if path.exists():
        saved = json.loads(path.read_text())
        # Results saved before averaging and EMAs existed are of the plain last checkpoint;
        # those saved before evaluations named failure reasons are evaluated again (the
        # rollouts are seeded, so the same success rate comes back, with its reasons).
        has_reasons = all("failures" in s for s in saved["summaries"])
        defaults = {"average_last": None, "no_ema": False, "selected": None}
        if has_reasons and defaults | saved["key"] == key:
            print(f"Reusing {path} (same checkpoint, problems and horizon).", flush=True)
            return saved["summaries"]
    policy = averaged_model(run, average_last) if average_last else (checkpoint or run)
    summaries = evaluate(policy, root, episodes, seeds, False, device, gripper_vote, no_ema)
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps({"key": key, "summaries": summaries}, indent=2))
    return summaries


def select_checkpoint(run: Path, root: Path, args: argparse.Namespace, device: str | None) -> Path:
    """``optimus-select`` on ``run``: the problems after the ``args.episodes`` scored here."""
    from optimus_policy.selection import SelectConfig, select

    config = SelectConfig(
        run=run,
        dataset=root,
        episodes=args.select,
        skip=args.episodes,
        from_step=args.select_from_step,
        device=device,
    )
    result = select(config)
    print(result.table)
    return result.selected


def copy_selection(run: Path, out: Path, kind: str) -> None:
    """Keep a run's selection table beside the report: runs live outside the repository."""
    import shutil

    out.mkdir(parents=True, exist_ok=True)
    for source in sorted((run / "selection").glob("selection.*")):
        shutil.copy2(source, out / f"{kind}_{source.name}")


def averaged_model(run: Path, last: int) -> Path:
    """The average of ``run``'s last ``last`` checkpoints, made once and then reused."""
    from optimus_policy.averaging import average_checkpoints
    from optimus_policy.checkpoints import AVERAGING_RECORD, pretrained_dir, run_checkpoints

    checkpoints = run_checkpoints(run)[-last:]  # main() skips runs with fewer
    out = run / "averaged" / f"last{last}" / "pretrained_model"
    sources = [str(pretrained_dir(c)) for c in checkpoints]
    record = out / AVERAGING_RECORD
    if not record.exists() or json.loads(record.read_text()) != sources:
        average_checkpoints(checkpoints, out)
    return out


def longest_shorter_run(head: str, tail: str, steps: int) -> Path | None:
    """The finished run of the same recipe with the most steps below ``steps``, if any.

    Continuing it (``optimus train --continue-from``) trains what a fresh run would, since
    the schedule's length is its own (100K steps) and not the run's, and saves the hours.
    """
    from optimus_policy.checkpoints import checkpoint_step, last_checkpoint

    pattern = re.compile(re.escape(head) + r"(\d+)" + re.escape(tail))
    found = []
    for candidate in RUNS.glob(f"{head}*{tail}"):
        match = pattern.fullmatch(candidate.name)
        planned = int(match[1]) if match else steps
        checkpoint = last_checkpoint(candidate) if planned < steps else None
        if checkpoint is not None and checkpoint_step(checkpoint) >= planned:  # finished
            found.append((planned, candidate.resolve()))
    return max(found)[1] if found else None


def training_record(run: Path, checkpoint: Path | None = None) -> dict:
    """What the run's last checkpoint (or ``checkpoint``) says: steps, batch, schedule."""
    from optimus_policy.checkpoints import checkpoint_step, last_checkpoint

    chosen = checkpoint or last_checkpoint(run)
    if chosen is None:
        raise FileNotFoundError(f"{run} has no checkpoints/last to evaluate.")
    config = json.loads((chosen / "train_config.json").read_text())
    origin = run / "continued_from.json"  # optimus train --continue-from
    return {
        "run": str(run),
        "steps": checkpoint_step(chosen),
        "batch_size": config["batch_size"],
        "lr": config["optimizer"]["lr"],
        "scheduler": config["scheduler"],
        "gmm_min_std": config["policy"].get("gmm_min_std"),
        "ema_decay": config["policy"].get("ema_decay"),
        "dtype": config["policy"].get("dtype"),
        "seed": config["seed"],
        "continued_from": json.loads(origin.read_text()) if origin.exists() else None,
        "checkpoint": str(checkpoint) if checkpoint else None,  # None: the last
    }


def parse_runs(pairs: list[str]) -> dict[str, Path]:
    runs = {}
    for pair in pairs:
        kind, _, path = pair.partition("=")
        if kind not in POLICIES or not path:
            raise SystemExit(f"--run takes KIND=DIR with KIND one of {POLICIES}, got {pair!r}.")
        runs[kind] = Path(path).resolve()
    return runs


def plot(summaries: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [s["name"] for s in summaries]
    means = [100 * s["success_mean"] for s in summaries]
    intervals = [s["success_ci95"] or (s["success_mean"],) * 2 for s in summaries]
    low = [100 * (s["success_mean"] - ci[0]) for s, ci in zip(summaries, intervals, strict=True)]
    high = [100 * (ci[1] - s["success_mean"]) for s, ci in zip(summaries, intervals, strict=True)]
    figure, axis = plt.subplots(figsize=(10, 4.5))
    axis.bar(names, means, yerr=[low, high], capsize=4, color="#4477aa")
    axis.axhline(100 * TARGET, color="k", linestyle="--", linewidth=1, label="target 95%")
    axis.set(
        ylabel="success (%)",
        ylim=(0, 105),
        title="Optimus/Stack-v0, 50 held-out problems x 3 seeds",
    )
    axis.legend(loc="upper left")
    plt.xticks(rotation=25, ha="right", fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demos", type=int, default=1000)
    parser.add_argument("--preset", default="lowdim")
    parser.add_argument(
        "--tcp-relative-state",
        action="store_true",
        help="datagen --tcp-relative-state: the state also holds each cube minus the TCP",
    )
    parser.add_argument("--action-noise", type=float, default=0.1, help="datagen noise std")
    parser.add_argument(
        "--action-noise-rotation", type=float, default=0.02, help="its std on rotations"
    )
    parser.add_argument("--steps", type=int, default=40_000, help="for the Transformer-GMM")
    parser.add_argument("--baseline-steps", type=int, default=10_000, help="for the baselines")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument(
        "--decay-steps", type=int, default=None, help="learning-rate decay (default 100K)"
    )
    parser.add_argument("--batch-size", type=int, default=16, help="the paper's is 16")
    parser.add_argument("--lr", type=float, default=None, help="peak learning rate (1e-4)")
    parser.add_argument(
        "--dtype",
        choices=("float32", "bfloat16"),
        default=None,
        help="autocast precision of the training update (default: bf16 on CUDA only)",
    )
    parser.add_argument("--policies", nargs="+", default=list(POLICIES))
    parser.add_argument("--run", nargs="*", default=[], help="KIND=DIR: evaluate, don't train")
    parser.add_argument(
        "--gripper-vote",
        nargs="*",
        default=None,
        metavar="KIND",
        help="also evaluate with it: every policy type, or only those named",
    )
    parser.add_argument(
        "--supervise-all-steps",
        action="store_true",
        help="also a Transformer-GMM with the loss on every window position",
    )
    parser.add_argument(
        "--average-last",
        type=int,
        default=None,
        metavar="N",
        help="also evaluate the average of each run's last N checkpoints",
    )
    parser.add_argument(
        "--ema-decay", type=float, default=None, help="train with a weight EMA (e.g. 0.9999)"
    )
    parser.add_argument(
        "--gmm-min-std", type=float, default=None, help="GMM scale floor in training (1e-4)"
    )
    parser.add_argument(
        "--train-seed",
        type=int,
        default=None,
        help="LeRobot's training seed (default 1000): another run of the same recipe",
    )
    parser.add_argument(
        "--at-step",
        type=int,
        default=None,
        metavar="N",
        help="score the Transformer-GMM's checkpoint saved at step N of its run, untrained",
    )
    parser.add_argument(
        "--select",
        type=int,
        default=None,
        metavar="N",
        help="also score the checkpoint optimus-select picks on N later validation problems",
    )
    parser.add_argument(
        "--select-from-step", type=int, default=0, help="with --select: ignore earlier ones"
    )
    parser.add_argument(
        "--no-expert", action="store_true", help="no TAMP expert row (another table has it)"
    )
    parser.add_argument("--device", default=None)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    if args.average_last is not None and args.average_last < 2:
        raise SystemExit("--average-last needs at least 2 checkpoints.")
    if args.at_step is not None and args.average_last:
        raise SystemExit("--at-step scores one checkpoint; drop --average-last.")
    if args.select is not None and (args.select < 1 or args.at_step is not None):
        raise SystemExit("--select needs N >= 1 and picks among checkpoints; drop --at-step.")
    if args.at_step is not None and not 0 < args.at_step <= args.steps:
        raise SystemExit(f"--at-step must be in (0, --steps={args.steps}], got {args.at_step}.")
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    root = dataset(
        args.demos,
        args.preset,
        args.action_noise,
        args.action_noise_rotation,
        args.tcp_relative_state,
    )
    summaries = []
    given = parse_runs(args.run)
    if unused := sorted(set(given) - set(args.policies)):
        raise SystemExit(f"--run names {unused}, which --policies leaves out; add them there.")
    voting = set(args.policies) if args.gripper_vote == [] else set(args.gripper_vote or ())
    if unused := sorted(voting - set(args.policies)):
        raise SystemExit(f"--gripper-vote names {unused}, which --policies leaves out.")
    training, skipped = {}, []
    recipe = Recipe(
        batch_size=args.batch_size,
        lr=args.lr,
        decay_steps=args.decay_steps,
        gmm_min_std=args.gmm_min_std,
        ema_decay=args.ema_decay,
        seed=args.train_seed,
        dtype=args.dtype,
    )
    entries = [(kind, False) for kind in args.policies]
    if args.supervise_all_steps:
        if POLICIES[0] not in args.policies:
            raise SystemExit(f"--supervise-all-steps needs {POLICIES[0]} in --policies.")
        entries.insert(args.policies.index(POLICIES[0]) + 1, (POLICIES[0], True))
    for kind, all_steps in entries:
        steps = args.steps if kind == POLICIES[0] else args.baseline_steps
        checkpoint = None
        if kind == POLICIES[0] and args.at_step is not None:
            from optimus_policy.checkpoints import last_checkpoint

            head, tail = run_name_parts(kind, root, args.preset, recipe, all_steps)
            run = (None if all_steps else given.get(kind)) or RUNS / f"{head}{steps}{tail}"
            run = run.resolve()
            checkpoint = saved_checkpoint(run, args.at_step)
            if checkpoint.resolve() == (last_checkpoint(run) or run).resolve():
                checkpoint = None  # the last one: share its saved results
        else:
            run = (None if all_steps else given.get(kind)) or train(
                kind, root, args.preset, steps, recipe, args.device, all_steps
            )
        record = training_record(run, checkpoint)
        training[kind + (" (all steps)" if all_steps else "")] = record
        averages: tuple[int | None, ...] = (None,)
        if args.average_last:
            from optimus_policy.checkpoints import run_checkpoints

            if len(run_checkpoints(run)) >= args.average_last:
                averages += (args.average_last,)
            else:
                skipped.append(run.name)
                print(f"{run.name}: fewer than {args.average_last} checkpoints, not averaged.")
        weights = (False, True) if record["ema_decay"] is not None else (False,)
        for average in averages:
            for vote in (False, True) if kind in voting else (False,):
                for no_ema in weights:
                    summaries += evaluate_cached(
                        run,
                        root,
                        args.episodes,
                        args.seeds,
                        args.device,
                        vote,
                        average,
                        no_ema,
                        checkpoint,
                    )
        if args.select:
            picked = select_checkpoint(run, root, args, args.device)
            summaries += evaluate_cached(
                run, root, args.episodes, args.seeds, args.device, False, checkpoint=picked
            )
            copy_selection(run, args.out, kind)
        print(json.dumps(summaries, indent=1), flush=True)  # so far, in case a later one fails
    if not args.no_expert:
        summaries += evaluate(None, root, args.episodes, args.seeds, True, args.device)
    from optimus_policy.evaluation.report import Summary, markdown

    table = markdown(
        [
            Summary(**{**s, "success_ci95": s["success_ci95"] and tuple(s["success_ci95"])})
            for s in summaries
        ]
    )
    report = {
        "dataset": str(root),
        "demos": args.demos,
        "preset": args.preset,
        "action_noise": args.action_noise,
        "action_noise_rotation": args.action_noise_rotation,
        "tcp_relative_state": args.tcp_relative_state,
        "training": training,
        "episodes": args.episodes,
        "seeds": args.seeds,
        "average_last": args.average_last,
        "averaging_skipped": skipped,
        "summaries": summaries,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "policy_success.json").write_text(json.dumps(report, indent=2))
    header = (
        f"# Policies on Optimus/Stack-v0 ({args.demos} TAMP demos with action noise "
        f"{args.action_noise:g} (rotation {args.action_noise_rotation})"
        + (", cube positions relative to the TCP in the state" if args.tcp_relative_state else "")
        + f", preset {args.preset}, "
        f"{args.episodes} held-out problems x {args.seeds} seeds)\n\n"
        "Training: "
        + "; ".join(
            f"{k} {t['steps']} steps at batch {t['batch_size']}, learning rate {t['lr']:g} "
            f"decayed over {t['scheduler']['decay_steps']} steps"
            + ("" if t["gmm_min_std"] in (None, 1e-4) else f", GMM scale floor {t['gmm_min_std']}")
            + ("" if t["ema_decay"] is None else f", weight EMA {t['ema_decay']:g}")
            + (", bf16 autocast" if t.get("dtype") == "bfloat16" else "")
            + f", training seed {t['seed']}"
            + ("" if not t.get("checkpoint") else f" (a checkpoint of {Path(t['run']).name})")
            for k, t in training.items()
        )
        + "\n\n"
    )
    if args.select:
        header += (
            f"Rows marked 'selected at step N': the checkpoint (and EMA or training weights) "
            f"of its run that scored best on {args.select} other validation problems "
            f"(numbers {args.episodes + 1} to {args.episodes + args.select}), one seed "
            "(optimus-select; each run's candidates are in KIND_selection.md beside this file).\n\n"
        )
    if args.average_last:
        header += (
            f"Rows marked 'checkpoints averaged': the uniform average of a run's last "
            f"{args.average_last} checkpoints, {SAVE_FREQ} steps apart"
            + (f" (too few checkpoints: {', '.join(skipped)})" if skipped else "")
            + ".\n\n"
        )
    (args.out / "policy_success.md").write_text(header + table + "\n")
    plot(summaries, args.out / "policy_success.png")
    print(header + table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
