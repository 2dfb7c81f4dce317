"""``optimus-select``: pick a run's checkpoint by rollouts on validation problems of its own.

    optimus-select --run outputs/train/stack --dataset data/stack [--episodes 25 --skip 50]
    optimus-eval --policy outputs/train/stack/selected --dataset data/stack

Why, and what it writes: :mod:`optimus_policy.selection`, whose
:func:`~optimus_policy.selection.select` of a
:class:`~optimus_policy.selection.SelectConfig` this command calls.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from optimus_policy.checkpoints import WEIGHTS
from optimus_policy.errors import OptimusPolicyError, exit_with_error
from optimus_policy.selection import SelectConfig, select


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(
        prog="optimus-select", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--run", type=Path, required=True, help="a lerobot-train output dir")
    parser.add_argument("--dataset", type=Path, required=True, help="the dataset it was trained on")
    parser.add_argument("--episodes", type=int, default=25, help="selection problems")
    parser.add_argument(
        "--skip",
        type=int,
        default=50,
        help="validation episodes left to optimus-eval (its --episodes); selection uses later ones",
    )
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    parser.add_argument("--from-step", type=int, default=0, help="ignore earlier checkpoints")
    parser.add_argument("--weights", choices=("both", *WEIGHTS), default="both")
    parser.add_argument("--device", default=None)
    parser.add_argument("--workers", type=int, default=1, help="processes per candidate")
    parser.add_argument("--out", type=Path, default=None, help="default: RUN/selected")
    return parser


def config_from_args(args: argparse.Namespace) -> SelectConfig:
    """The :class:`SelectConfig` that parsed ``optimus-select`` flags ask for."""
    return SelectConfig(
        run=args.run,
        dataset=args.dataset,
        episodes=args.episodes,
        skip=args.skip,
        seeds=args.seeds,
        seed=args.seed,
        from_step=args.from_step,
        weights=args.weights,
        device=args.device,
        workers=args.workers,
        out=args.out,
    )


def run(args: argparse.Namespace) -> int:
    """Select for parsed ``args``, then print the candidates' table and the pick."""
    try:
        result = select(config_from_args(args))
    except OptimusPolicyError as error:
        exit_with_error("optimus-select", error)
    if not result.plotted:
        print("matplotlib is not installed: no selection.png (pip install matplotlib).")
    print(result.table)
    selected = result.selected.parent
    print(f"Wrote {result.selected}; score it with optimus-eval --policy {selected}")
    return 0


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    return run(build_parser().parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
