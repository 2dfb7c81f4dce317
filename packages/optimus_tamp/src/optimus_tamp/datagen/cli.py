"""``optimus-datagen``: TAMP demonstrations into a LeRobot v3 dataset.

    optimus-datagen --env Optimus/Stack-v0 --num-demos 1000 --workers 2 --out data/stack

Rerunning an interrupted command resumes it. ``--format hdf5`` also writes the robomimic
layout to ``<out>/robomimic.hdf5``.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from optimus_tamp.datagen.config import DatagenConfig
from optimus_tamp.errors import InvalidInputError


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(
        prog="optimus-datagen", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--env", required=True, help="an Optimus env id, e.g. Optimus/Stack-v0")
    parser.add_argument("--num-demos", type=int, required=True, help="demos kept after filtering")
    parser.add_argument("--out", type=Path, required=True, help="dataset root (must not exist)")
    parser.add_argument("--workers", type=int, default=1, help="processes (one env each)")
    parser.add_argument("--seed", type=int, default=0, help="episode seeds are seed, seed+1, ...")
    parser.add_argument("--format", choices=("lerobot", "hdf5"), default="lerobot")
    parser.add_argument(
        "--control-mode", default="ee_delta_pose", choices=("ee_delta_pose", "joint_delta_position")
    )
    parser.add_argument("--image-size", type=int, default=84)
    parser.add_argument(
        "--cameras",
        nargs="+",
        default=None,
        help="camera names (default: the task's); 'none' writes a state-only dataset",
    )
    parser.add_argument(
        "--plan-budget",
        type=float,
        default=None,
        help="seconds per plan up to two objects; each further object adds 2.5 s "
        "(default: the env's recommended budget, else 5)",
    )
    parser.add_argument("--stall-steps", type=int, default=5)
    parser.add_argument(
        "--action-noise",
        type=float,
        default=0.0,
        help="std of Gaussian noise on the executed arm actions (normalised units); the "
        "labels stay the expert's clean actions, so demos show corrections (DART)",
    )
    parser.add_argument(
        "--action-noise-rotation",
        type=float,
        default=None,
        help="its std on the ee_delta_pose rotation dims (default: --action-noise)",
    )
    parser.add_argument("--max-episodes", type=int, default=None)
    parser.add_argument("--plan-shard-size", type=int, default=5, help="seeds per plan shard")
    parser.add_argument("--render-shard-size", type=int, default=20, help="demos per shard")
    parser.add_argument("--repo-id", default=None)
    parser.add_argument(
        "--tcp-relative-state",
        action="store_true",
        help="environment_state also holds each object's position relative to the TCP",
    )
    return parser


def _cameras(names: list[str] | None) -> tuple[str, ...] | None:
    if names is None:
        return None
    if names == ["none"]:
        return ()
    if "none" in names:
        raise InvalidInputError("--cameras none cannot be combined with camera names.")
    return tuple(names)


def config_from_args(args: argparse.Namespace) -> DatagenConfig:
    from optimus_envs import ENV_IDS, UnknownEnvIdError

    if args.env not in ENV_IDS:
        valid = ", ".join(ENV_IDS)
        raise UnknownEnvIdError(f"Unknown environment id {args.env!r}. Valid ids: {valid}")
    return DatagenConfig(
        env_id=args.env,
        num_demos=args.num_demos,
        out=args.out.resolve(),
        seed=args.seed,
        workers=args.workers,
        control_mode=args.control_mode,
        image_size=args.image_size,
        camera_names=_cameras(args.cameras),
        plan_budget_s=args.plan_budget,
        stall_steps=args.stall_steps,
        action_noise=args.action_noise,
        action_noise_rotation=args.action_noise_rotation,
        max_episodes=args.max_episodes,
        plan_shard_size=args.plan_shard_size,
        render_shard_size=args.render_shard_size,
        write_hdf5=args.format == "hdf5",
        repo_id=args.repo_id,
        tcp_relative_state=args.tcp_relative_state,
    )


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    args = build_parser().parse_args(argv)
    from optimus_envs import MissingAssetError, UnknownEnvIdError, exit_on_user_error
    from optimus_tamp.errors import (
        DatasetConflictError,
        DatasetNotFoundError,
        DemoShortfallError,
    )

    user_errors = (
        UnknownEnvIdError,
        MissingAssetError,
        InvalidInputError,
        DatasetConflictError,
        DatasetNotFoundError,
        DemoShortfallError,
    )
    with exit_on_user_error("optimus-datagen", *user_errors):
        config = config_from_args(args)
        from optimus_tamp.datagen.generate import generate

        summary = generate(config)
    print(summary.table())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
