"""The ``optimus`` command. It only parses arguments and calls into the packages."""

from __future__ import annotations

import argparse
import os
import sys


def _quickstart(args: argparse.Namespace) -> int:
    from optimus_cli.quickstart import run

    return run(args)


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


def _train(args: argparse.Namespace) -> int:
    from optimus_policy.cli.train import run

    return run(args, args.lerobot_flags)


def _eval(args: argparse.Namespace) -> int:
    from optimus_policy.cli.evaluate import run

    if not args.expert:
        return run(args)
    from optimus_cli.expert import TampExpertBaseline  # the planner, only when asked for

    return run(args, (TampExpertBaseline(),))


def _average(args: argparse.Namespace) -> int:
    from optimus_policy.cli.average import run

    return run(args)


def _select(args: argparse.Namespace) -> int:
    from optimus_policy.cli.select import run

    return run(args)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="optimus", description="Optimus command line.")
    commands = parser.add_subparsers(dest="command", required=True)

    from optimus_cli.quickstart import DEFAULT_ENV, add_arguments

    quickstart = commands.add_parser(
        "quickstart",
        help=f"The main job on its embedded default ({DEFAULT_ENV}): TAMP data, training, eval.",
    )
    add_arguments(quickstart)
    quickstart.set_defaults(handler=_quickstart)

    from optimus_envs.rollout import build_parser as build_rollout_parser

    rollout = commands.add_parser("rollout", help="Roll out a policy and save video.")
    build_rollout_parser(rollout)
    rollout.set_defaults(handler=_rollout)

    from optimus_tamp.datagen.cli import build_parser as build_datagen_parser

    datagen = commands.add_parser("datagen", help="TAMP demonstrations into a LeRobot dataset.")
    build_datagen_parser(datagen)
    datagen.set_defaults(handler=_datagen)

    from optimus_policy.cli.train import build_parser as build_train_parser

    train = commands.add_parser("train", help="Train a policy with lerobot-train.")
    build_train_parser(train)
    train.set_defaults(handler=_train)

    from optimus_policy.cli.evaluate import build_parser as build_eval_parser

    evaluation = commands.add_parser("eval", help="Evaluate on held-out TAMP problems.")
    build_eval_parser(evaluation)
    evaluation.set_defaults(handler=_eval)

    from optimus_policy.cli.average import build_parser as build_average_parser

    average = commands.add_parser("average", help="Average the weights of a run's checkpoints.")
    build_average_parser(average)
    average.set_defaults(handler=_average)

    from optimus_policy.cli.select import build_parser as build_select_parser

    select = commands.add_parser(
        "select", help="Pick a run's checkpoint by rollouts on validation problems of its own."
    )
    build_select_parser(select)
    select.set_defaults(handler=_select)
    return parser


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    argv = sys.argv[1:] if argv is None else argv
    # As with optimus-train, flags after "--" go to lerobot-train unchanged.
    split = argv.index("--") if "--" in argv else len(argv)
    parser = build_parser()
    args = parser.parse_args(argv[:split])
    args.lerobot_flags = argv[split + 1 :]
    if args.lerobot_flags and args.command != "train":
        parser.error(f"only `optimus train` takes flags after --, not `optimus {args.command}`.")
    from optimus_envs import InvalidInputError, MissingAssetError, UnknownEnvIdError
    from optimus_policy.errors import OptimusPolicyError, exit_with_error
    from optimus_tamp.errors import OptimusTampError

    # Our errors name the problem and the fix: one line and exit 2, not a traceback.
    user_errors = (
        OptimusPolicyError,
        OptimusTampError,
        UnknownEnvIdError,
        InvalidInputError,
        MissingAssetError,
    )
    try:
        return args.handler(args)
    except user_errors as error:
        exit_with_error(f"optimus {args.command}", error)


if __name__ == "__main__":
    raise SystemExit(main())
