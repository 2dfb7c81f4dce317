"""``optimus-average``: one policy from the uniform average of a run's saved checkpoints.

    optimus-average --run outputs/train/stack --last 3 [--out DIR]
    optimus-average --checkpoints RUN/checkpoints/030000 RUN/checkpoints/040000 --out DIR

Why, and what it writes: :mod:`optimus_policy.averaging`, whose
:func:`~optimus_policy.averaging.average` of an
:class:`~optimus_policy.averaging.AverageConfig` this command calls.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from optimus_policy.averaging import AverageConfig, average
from optimus_policy.errors import OptimusPolicyError, exit_with_error


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(
        prog="optimus-average", description=__doc__.splitlines()[0]
    )
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--run", type=Path, help="a lerobot-train output dir")
    source.add_argument(
        "--checkpoints", type=Path, nargs="+", help="checkpoint dirs of one run, newest last"
    )
    parser.add_argument("--last", type=int, default=3, help="with --run: how many, newest")
    parser.add_argument("--out", type=Path, default=None, help="default: RUN/averaged/lastN")
    return parser


def config_from_args(args: argparse.Namespace) -> AverageConfig:
    """The :class:`AverageConfig` that parsed ``optimus-average`` flags ask for."""
    return AverageConfig(
        run=args.run, checkpoints=tuple(args.checkpoints or ()), last=args.last, out=args.out
    )


def run(args: argparse.Namespace) -> int:
    """Average what the parsed ``args`` name and say where the result went."""
    try:
        result = average(config_from_args(args))
    except OptimusPolicyError as error:
        exit_with_error("optimus-average", error)
    print(f"Averaged {', '.join(str(c) for c in result.checkpoints)} into {result.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return run(build_parser().parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
