"""The ``optimus`` command. It only parses arguments and calls into the packages."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

QUICKSTART_ENV = "Optimus/Stack-v0"
QUICKSTART_DEMOS = 10


def _quickstart(args: argparse.Namespace) -> int:
    """TAMP expert video, then a small TAMP dataset, on the embedded default env."""
    from optimus_envs.rollout import format_summary
    from optimus_tamp.datagen.config import DatagenConfig
    from optimus_tamp.datagen.generate import generate
    from optimus_tamp.rollout import expert_rollout

    rollout = expert_rollout(QUICKSTART_ENV, args.seed, args.out / "rollout")
    print(format_summary(rollout))
    dataset = args.out / "dataset"
    summary = generate(
        DatagenConfig(
            QUICKSTART_ENV, args.demos, dataset.resolve(), seed=args.seed, workers=args.workers
        )
    )
    print(summary.table())
    return 0 if rollout.success and summary.kept == args.demos else 1


def _rollout(args: argparse.Namespace) -> int:
    from optimus_envs.rollout import format_summary, run_rollout

    if args.policy == "tamp":
        from optimus_tamp.rollout import expert_rollout

        summary = expert_rollout(args.env, args.seed, args.out, args.max_steps)
    else:
        summary = run_rollout(args.env, args.policy, args.seed, args.out, args.max_steps)
    print(format_summary(summary))
    return 0


def _datagen(args: argparse.Namespace) -> int:
    from optimus_tamp.datagen.cli import config_from_args
    from optimus_tamp.datagen.generate import generate

    print(generate(config_from_args(args)).table())
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="optimus", description="Optimus command line.")
    commands = parser.add_subparsers(dest="command", required=True)

    quickstart = commands.add_parser(
        "quickstart",
        help=f"The main job on its embedded default ({QUICKSTART_ENV}): TAMP video and dataset.",
    )
    quickstart.add_argument("--seed", type=int, default=0)
    quickstart.add_argument("--demos", type=int, default=QUICKSTART_DEMOS)
    quickstart.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    quickstart.add_argument("--out", type=Path, default=Path("outputs/quickstart"))
    quickstart.set_defaults(handler=_quickstart)

    from optimus_envs.rollout import build_parser as build_rollout_parser

    rollout = commands.add_parser("rollout", help="Roll out a policy and save video.")
    build_rollout_parser(rollout)
    rollout.set_defaults(handler=_rollout)

    from optimus_tamp.datagen.cli import build_parser as build_datagen_parser

    datagen = commands.add_parser("datagen", help="TAMP demonstrations into a LeRobot dataset.")
    build_datagen_parser(datagen)
    datagen.set_defaults(handler=_datagen)
    return parser


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    args = build_parser().parse_args(argv)
    return args.handler(args)


if __name__ == "__main__":
    raise SystemExit(main())
