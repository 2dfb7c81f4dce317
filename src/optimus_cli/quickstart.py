"""The main job: TAMP data, a Transformer-GMM trained on it, and both evaluated.

``optimus quickstart`` on its embedded default (``Optimus/Stack-v0``):

1. a TAMP expert video (``rollout/``);
2. ``--num-demos`` TAMP demonstrations into a LeRobot dataset (``dataset/``; state-only
   for the ``lowdim`` preset, with cameras otherwise), with ``--action-noise`` on the
   executed actions (0.1, and 0.02 on rotations) so the demos show corrections;
3. ``lerobot-train`` of ``optimus_transformer_gmm`` for ``--steps`` (``train/``), with the
   GMM scale floor at ``--gmm-min-std`` (0.01; the paper's is 1e-4) and acting with an
   EMA of the weights (``--ema-decay``, 0.9999). On 1000 Stack demos the floor took the
   policy from 60.7% to 97.3% after 40K steps, and the EMA lifted it from 64% to 88% at
   10K steps (though not at 40K; ``benchmarks/results``). ``--paper-recipe`` trains the
   paper's instead;
4. ``optimus-eval`` of the policy and of the TAMP expert on the dataset's validation
   problems (``eval/``; the first ``--eval-episodes`` of them when given), ending in one
   table, and the wall time of each phase (also in ``timings.json``).

The defaults fit in the 30-minute budget on two CPU cores (20.9 minutes on the README's
host, its first 9 beside another job); the same command scales up with
``--num-demos 1000 --steps 100000 --preset 30M --device cuda``.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

DEFAULT_ENV = "Optimus/Stack-v0"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--num-demos", type=int, default=100)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--preset", default="lowdim", choices=("lowdim", "30M", "100M"))
    parser.add_argument("--device", default=None, help="cuda or cpu (default: cuda if present)")
    parser.add_argument("--workers", type=int, default=2, help="data-generation processes")
    parser.add_argument("--action-noise", type=float, default=0.1, help="demo action noise std")
    parser.add_argument(
        "--action-noise-rotation", type=float, default=0.02, help="its std on rotations"
    )
    parser.add_argument("--gmm-min-std", type=float, default=0.01, help="GMM scale floor")
    parser.add_argument("--ema-decay", type=float, default=0.9999, help="weight EMA decay")
    parser.add_argument(
        "--paper-recipe",
        action="store_true",
        help="the paper's GMM floor (1e-4) and no weight EMA, instead of the two above",
    )
    parser.add_argument("--eval-seeds", type=int, default=3)
    parser.add_argument(
        "--eval-episodes",
        type=int,
        default=None,
        help="held-out problems to evaluate on (default: all of the dataset's)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("outputs/quickstart"))


@dataclass
class PhaseTimes:
    """Wall seconds per phase; a phase reused from an interrupted run counts its reuse."""

    seconds: dict[str, float] = field(default_factory=dict)
    _started: float = field(default_factory=time.perf_counter, init=False, repr=False)

    def mark(self, phase: str) -> None:
        now = time.perf_counter()
        self.seconds[phase] = now - self._started
        self._started = now

    def table(self) -> str:
        rows = [f"| {phase} | {s / 60:.1f} |" for phase, s in self.seconds.items()]
        total = sum(self.seconds.values()) / 60
        return "\n".join(["| phase | minutes |", "|---|---:|", *rows, f"| total | {total:.1f} |"])

    def as_dict(self) -> dict[str, float]:
        return dict(self.seconds)


def run(args: argparse.Namespace) -> int:
    from optimus_envs.rollout import format_summary
    from optimus_policy.evaluation.cli import build_parser as eval_parser
    from optimus_policy.evaluation.cli import evaluate
    from optimus_tamp.datagen.config import DatagenConfig
    from optimus_tamp.datagen.generate import generate
    from optimus_tamp.rollout import expert_rollout

    if args.eval_episodes is not None and args.eval_episodes < 1:
        raise SystemExit(f"--eval-episodes must be at least 1, got {args.eval_episodes}.")
    out = args.out.resolve()
    times = PhaseTimes()
    print(format_summary(expert_rollout(DEFAULT_ENV, args.seed, out / "rollout")))
    times.mark("TAMP expert video")

    dataset = out / "dataset"
    cameras = () if args.preset == "lowdim" else None
    summary = generate(
        DatagenConfig(
            DEFAULT_ENV,
            args.num_demos,
            dataset,
            seed=args.seed,
            workers=args.workers,
            camera_names=cameras,
            action_noise=args.action_noise,
            action_noise_rotation=args.action_noise_rotation,
        )
    )
    print(summary.table())
    times.mark("TAMP data generation")

    train = out / "train"
    if _train(train, dataset, args) != 0:
        return 1
    times.mark("training")

    episodes = _validation_count(dataset)
    if args.eval_episodes is not None:
        episodes = min(episodes, args.eval_episodes)
    eval_args = eval_parser().parse_args(
        [
            "--policy",
            str(train),
            "--dataset",
            str(dataset),
            "--episodes",
            str(episodes),
            "--seeds",
            str(args.eval_seeds),
            "--expert",
            "--out",
            str(out / "eval"),
        ]
        + (["--device", args.device] if args.device else [])
    )
    report = evaluate(eval_args)
    (out / "eval").mkdir(parents=True, exist_ok=True)
    (out / "eval" / "eval.json").write_text(json.dumps(report, indent=2))
    times.mark("evaluation")
    (out / "timings.json").write_text(json.dumps(times.as_dict(), indent=2))
    print(
        f"\n{DEFAULT_ENV}: {summary.kept} TAMP demos, {args.steps} training steps, "
        f"{episodes} held-out problems x {args.eval_seeds} seeds\n"
    )
    print(report["table"])
    print()
    print(times.table())
    return 0


def _train(train: Path, dataset: Path, args: argparse.Namespace) -> int:
    """Train, resume an interrupted run from its last checkpoint, or reuse a finished one."""
    import shutil

    from optimus_policy.train import checkpoint_step, last_checkpoint
    from optimus_policy.train import main as train_main

    checkpoint = last_checkpoint(train)
    if checkpoint is not None and checkpoint_step(checkpoint) >= args.steps:
        print(f"Reusing the finished run in {train}.")
        return 0
    if checkpoint is not None:
        print(f"Resuming {train} from step {checkpoint_step(checkpoint)}.")
        return train_main(["--dataset", str(dataset), "--out", str(train), "--resume"])
    if train.exists():
        # Killed before its first checkpoint: nothing in it can be resumed.
        shutil.rmtree(train)
    command = [
        "--dataset",
        str(dataset),
        "--repo-id",
        "optimus/Stack-v0",
        "--preset",
        args.preset,
        "--steps",
        str(args.steps),
        "--save-freq",
        str(max(1, min(args.steps, 1000))),
        "--log-freq",
        "500",
        "--out",
        str(train),
    ]
    if args.device:
        command += ["--device", args.device]
    if not args.paper_recipe:  # LeRobot flags, passed through by optimus train
        command += ["--", f"--policy.gmm_min_std={args.gmm_min_std}"]
        command += [f"--policy.ema_decay={args.ema_decay}"]
    return train_main(command)


def _validation_count(dataset: Path) -> int:
    from optimus_policy.splits import episode_splits

    return len(episode_splits(dataset)["validation"])
