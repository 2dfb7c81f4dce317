"""``optimus-train``: LeRobot's own training pipeline with the OPTIMUS defaults.

    optimus-train --dataset data/stack --policy optimus_transformer_gmm --preset lowdim \\
        --steps 100000 --out outputs/train/stack_lowdim

It runs ``lerobot-train`` (no training loop of ours) and prints the exact command, so the
run can be reproduced or extended with any LeRobot flag (``--`` passes the rest through).
``--resume`` continues a killed run in place; ``--continue-from SHORTER_RUN --steps N``
trains a finished run on to ``N`` steps in a new ``--out``, leaving the shorter one as it
was. What it adds to ``lerobot-train``, and the library call behind it, are in
:mod:`optimus_policy.train` (:func:`~optimus_policy.train.train` of a
:class:`~optimus_policy.train.TrainConfig`).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from optimus_policy import POLICY_TYPES
from optimus_policy.errors import OptimusPolicyError, TrainingError, exit_with_error
from optimus_policy.train import (
    DEFAULT_SEED,
    PAPER_BATCH_SIZE,
    TrainConfig,
    default_num_workers,
    train,
)


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0 or not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text}")
    return value


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(
        prog="optimus-train", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--dataset", type=Path, required=True, help="LeRobot dataset root")
    parser.add_argument("--repo-id", default="optimus/dataset", help="the dataset's LeRobot id")
    parser.add_argument("--policy", default="optimus_transformer_gmm", choices=POLICY_TYPES)
    parser.add_argument("--preset", default="30M", choices=("30M", "100M", "lowdim"))
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--batch-size", type=int, default=PAPER_BATCH_SIZE)
    parser.add_argument(
        "--decay-steps",
        type=int,
        default=None,
        help="learning-rate decay length (default: the policy's, 100K)",
    )
    parser.add_argument(
        "--lr",
        type=_positive_float,
        default=None,
        help="peak learning rate, decayed to a tenth of it as the paper's (default: 1e-4)",
    )
    parser.add_argument("--device", default=None, help="cuda or cpu (default: cuda if present)")
    parser.add_argument(
        "--dtype",
        choices=("float32", "bfloat16", "auto"),
        default=None,
        help="autocast precision of the update (default: bfloat16 on CUDA, float32 on CPU); "
        "auto also picks bfloat16 on a CPU with native bf16 products, where it is faster",
    )
    parser.add_argument("--num-workers", type=int, default=default_num_workers())
    parser.add_argument("--save-freq", type=int, default=None, help="default: only at the end")
    parser.add_argument("--log-freq", type=int, default=200)
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED)
    parser.add_argument("--out", type=Path, required=True, help="LeRobot output_dir (new)")
    start = parser.add_mutually_exclusive_group()
    start.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --out from its last checkpoint (other flags are ignored)",
    )
    start.add_argument(
        "--continue-from",
        type=Path,
        default=None,
        metavar="RUN",
        help="train RUN's last checkpoint on to --steps in the new --out, with RUN's saved "
        "config (flags other than --steps are ignored); RUN is kept as it was",
    )
    return parser


def config_from_args(args: argparse.Namespace, lerobot_flags: Sequence[str] = ()) -> TrainConfig:
    """The :class:`TrainConfig` that parsed flags (and those after ``--``) ask for."""
    return TrainConfig(
        out=args.out,
        dataset=args.dataset,
        repo_id=args.repo_id,
        policy_type=args.policy,
        preset=args.preset,
        steps=args.steps,
        batch_size=args.batch_size,
        decay_steps=args.decay_steps,
        lr=args.lr,
        device=args.device,
        dtype=args.dtype,
        num_workers=args.num_workers,
        save_freq=args.save_freq,
        log_freq=args.log_freq,
        seed=args.seed,
        resume=args.resume,
        continue_from=args.continue_from,
        lerobot_flags=tuple(lerobot_flags),
    )


def run(args: argparse.Namespace, lerobot_flags: Sequence[str] = ()) -> int:
    """Train for parsed ``args`` plus ``lerobot_flags``; lerobot-train's exit status."""
    try:
        train(config_from_args(args, lerobot_flags))
    except TrainingError as error:
        return error.returncode  # lerobot-train has printed why
    except OptimusPolicyError as error:
        exit_with_error("optimus-train", error)
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    extra = argv[argv.index("--") + 1 :] if "--" in argv else []
    own = argv[: argv.index("--")] if "--" in argv else argv
    return run(build_parser().parse_args(own), extra)


if __name__ == "__main__":
    raise SystemExit(main())
