"""The ``optimus`` command. It only parses arguments and calls into the packages."""

from __future__ import annotations

import argparse
from pathlib import Path


def _quickstart(args: argparse.Namespace) -> int:
    from optimus_envs.rollout import format_summary, run_rollout

    summary = run_rollout("Optimus/Stack-v0", "scripted", args.seed, args.out)
    print(format_summary(summary))
    return 0 if summary.success else 1


def _rollout(args: argparse.Namespace) -> int:
    from optimus_envs.rollout import format_summary, run_rollout

    summary = run_rollout(args.env, args.policy, args.seed, args.out, args.max_steps)
    print(format_summary(summary))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="optimus", description="Optimus command line.")
    commands = parser.add_subparsers(dest="command", required=True)

    quickstart = commands.add_parser(
        "quickstart", help="The main job on its embedded default (Optimus/Stack-v0)."
    )
    quickstart.add_argument("--seed", type=int, default=0)
    quickstart.add_argument("--out", type=Path, default=Path("outputs/quickstart"))
    quickstart.set_defaults(handler=_quickstart)

    from optimus_envs.rollout import build_parser as build_rollout_parser

    rollout = commands.add_parser("rollout", help="Roll out a policy and save video.")
    build_rollout_parser(rollout)
    rollout.set_defaults(handler=_rollout)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.handler(args)


if __name__ == "__main__":
    raise SystemExit(main())
