"""The main job: TAMP data, a Transformer-GMM trained on it, and both evaluated.

``optimus quickstart`` on its embedded default (``Optimus/Stack-v0``):

1. a TAMP expert video (``rollout/``);
2. ``--num-demos`` TAMP demonstrations into a LeRobot dataset (``dataset/``; state-only
   for the ``lowdim`` preset, with cameras otherwise), with ``--action-noise`` on the
   executed actions (0.1, and 0.02 on rotations) so the demos show corrections;
3. ``lerobot-train`` of ``optimus_transformer_gmm`` for ``--steps`` (``train/``) with the
   CPU recipe (:class:`TrainingRecipe`): batch 64 under bf16 autocast where the device
   runs bf16 natively, a 2e-4 learning rate decayed to a tenth over the run, the GMM
   scale floor at 0.01 (the paper's is 1e-4) and acting with an EMA of the weights
   (0.9999). On the CPU it reaches a higher success in the same training time than the
   paper's batch 16 in float32 (``benchmarks/policy_success.py`` measures both recipes).
   Each setting has its flag, and ``--paper-recipe`` trains the paper's recipe instead;
4. an evaluation of the policy and of the TAMP expert on the dataset's validation
   problems (``eval/``; the first ``--eval-episodes`` of them when given), ending in one
   table, and the wall time of each phase (also in ``timings.json``).

Each phase is a library call (``optimus_tamp`` for the data,
:func:`optimus_policy.train.train` and :func:`optimus_policy.evaluation.evaluate` with
:class:`optimus_cli.expert.TampExpertBaseline`), not a command line built here. The
defaults are sized for the 30-minute budget on two CPU cores (``timings.json`` records
where a run's time went); the same command scales up with
``--num-demos 1000 --steps 100000 --preset 30M --device cuda``.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from optimus_policy.train import TrainConfig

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
    recipe = parser.add_argument_group(
        "training recipe", "defaults: the CPU recipe in the module docstring"
    )
    recipe.add_argument("--batch-size", type=int, default=None, help="default: 64")
    recipe.add_argument("--lr", type=float, default=None, help="peak learning rate (2e-4)")
    recipe.add_argument(
        "--decay-steps", type=int, default=None, help="its decay to a tenth (over --steps)"
    )
    recipe.add_argument(
        "--dtype",
        choices=("auto", "float32", "bfloat16"),
        default=None,
        help="autocast precision of the update; auto (the default) picks bfloat16 where "
        "the device runs it natively (CUDA, or a CPU with AVX-512-BF16 or AMX), else float32",
    )
    recipe.add_argument("--gmm-min-std", type=float, default=None, help="GMM scale floor (0.01)")
    recipe.add_argument("--ema-decay", type=float, default=None, help="weight EMA decay (0.9999)")
    recipe.add_argument(
        "--paper-recipe",
        action="store_true",
        help="train the paper's recipe instead: batch 16, learning rate 1e-4 decayed over "
        "100K steps, GMM floor 1e-4, no weight EMA, AMP on CUDA only",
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


@dataclass(frozen=True)
class TrainingRecipe:
    """How the main job trains, beyond the dataset and the step count.

    The default is the CPU recipe: batch 64 under bf16 autocast (on a CPU with native bf16
    about as fast per step as the paper's batch 16 in float32; ``benchmarks/
    train_throughput.py`` measures both), the paper's 1e-4 learning rate scaled by sqrt(4)
    for the 4x batch and decayed to a tenth over the run, the GMM scale floor at 0.01 and a
    weight EMA. ``None`` leaves a setting to :class:`optimus_policy.train.TrainConfig`,
    whose defaults are the paper's.
    """

    batch_size: int
    lr: float | None
    decay_steps: int | None
    dtype: str | None
    gmm_min_std: float | None
    ema_decay: float | None

    @classmethod
    def paper(cls) -> TrainingRecipe:
        from optimus_policy.train import PAPER_BATCH_SIZE

        return cls(PAPER_BATCH_SIZE, None, None, None, None, None)

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> TrainingRecipe:
        flags = {
            "--batch-size": args.batch_size,
            "--lr": args.lr,
            "--decay-steps": args.decay_steps,
            "--dtype": args.dtype,
            "--gmm-min-std": args.gmm_min_std,
            "--ema-decay": args.ema_decay,
        }
        if args.paper_recipe:
            given = [flag for flag, value in flags.items() if value is not None]
            if given:
                raise SystemExit(
                    f"--paper-recipe sets the whole training recipe; drop {', '.join(given)} "
                    "or drop --paper-recipe."
                )
            return cls.paper()
        recipe = cls(
            batch_size=64 if args.batch_size is None else args.batch_size,
            lr=2e-4 if args.lr is None else args.lr,
            decay_steps=args.steps if args.decay_steps is None else args.decay_steps,
            dtype=args.dtype or "auto",
            gmm_min_std=0.01 if args.gmm_min_std is None else args.gmm_min_std,
            ema_decay=0.9999 if args.ema_decay is None else args.ema_decay,
        )
        if recipe.batch_size < 1:
            raise SystemExit(f"--batch-size must be at least 1, got {recipe.batch_size}.")
        if recipe.decay_steps < 1:
            raise SystemExit(f"--decay-steps must be at least 1, got {recipe.decay_steps}.")
        if not 0 < recipe.lr < float("inf"):
            raise SystemExit(f"--lr must be a positive finite number, got {recipe.lr}.")
        if not 0 < recipe.gmm_min_std < float("inf"):
            raise SystemExit(f"--gmm-min-std must be positive, got {recipe.gmm_min_std}.")
        if not 0 < recipe.ema_decay < 1:
            raise SystemExit(f"--ema-decay must be in (0, 1), got {recipe.ema_decay}; try 0.9999.")
        return recipe

    def train_config(self, **run) -> TrainConfig:
        """The :class:`~optimus_policy.train.TrainConfig` of this recipe for ``run``'s
        dataset, output, steps and the rest."""
        from optimus_policy.train import TrainConfig

        options = {} if self.gmm_min_std is None else {"gmm_min_std": self.gmm_min_std}
        options |= {} if self.ema_decay is None else {"ema_decay": self.ema_decay}
        return TrainConfig(
            batch_size=self.batch_size,
            lr=self.lr,
            decay_steps=self.decay_steps,
            dtype=self.dtype,
            policy_options=options,
            **run,
        )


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
    from optimus_cli.expert import TampExpertBaseline
    from optimus_envs.rollout import format_summary
    from optimus_policy.evaluation import EvalConfig, evaluate
    from optimus_tamp.datagen.config import DatagenConfig
    from optimus_tamp.datagen.generate import generate
    from optimus_tamp.rollout import expert_rollout

    if args.eval_episodes is not None and args.eval_episodes < 1:
        raise SystemExit(f"--eval-episodes must be at least 1, got {args.eval_episodes}.")
    recipe = TrainingRecipe.from_args(args)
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
    if _train(train, dataset, args, recipe) != 0:
        return 1
    times.mark("training")

    episodes = _validation_count(dataset)
    if args.eval_episodes is not None:
        episodes = min(episodes, args.eval_episodes)
    config = EvalConfig(
        dataset=dataset,
        policy=train,
        episodes=episodes,
        seeds=args.eval_seeds,
        device=args.device,
        out=out / "eval",
    )
    result = evaluate(config, (TampExpertBaseline(),))
    result.write(out / "eval" / "eval.json")
    times.mark("evaluation")
    (out / "timings.json").write_text(json.dumps(times.as_dict(), indent=2))
    print(
        f"\n{DEFAULT_ENV}: {summary.kept} TAMP demos, {args.steps} training steps, "
        f"{episodes} held-out problems x {args.eval_seeds} seeds\n"
    )
    print(result.table)
    print()
    print(times.table())
    return 0


def _train(train: Path, dataset: Path, args: argparse.Namespace, recipe: TrainingRecipe) -> int:
    """Train, resume an interrupted run from its last checkpoint, or reuse a finished one;
    lerobot-train's exit status."""
    import shutil

    from optimus_policy.checkpoints import checkpoint_step, last_checkpoint
    from optimus_policy.errors import TrainingError
    from optimus_policy.train import TrainConfig
    from optimus_policy.train import train as train_policy

    checkpoint = last_checkpoint(train)
    if checkpoint is not None and checkpoint_step(checkpoint) >= args.steps:
        print(f"Reusing the finished run in {train}.")
        return 0
    if checkpoint is not None:
        print(f"Resuming {train} from step {checkpoint_step(checkpoint)}.")
        config = TrainConfig(out=train, resume=True)
    else:
        if train.exists():
            # Killed before its first checkpoint: nothing in it can be resumed.
            shutil.rmtree(train)
        config = recipe.train_config(
            out=train,
            dataset=dataset,
            repo_id="optimus/Stack-v0",
            preset=args.preset,
            steps=args.steps,
            save_freq=max(1, min(args.steps, 1000)),
            log_freq=500,
            device=args.device,
        )
    try:
        train_policy(config)
    except TrainingError as error:
        return error.returncode
    return 0


def _validation_count(dataset: Path) -> int:
    from optimus_policy.splits import episode_splits

    return len(episode_splits(dataset)["validation"])
