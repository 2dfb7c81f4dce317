"""``optimus-eval``: the paper's protocol on held-out TAMP problems.

    optimus-eval --policy outputs/train/stack/checkpoints/last/pretrained_model \\
        --dataset data/stack --episodes 50 --seeds 3 [--videos]

Resets the env (the one the dataset was generated in, with the same kwargs) to the
initial simulator states of the dataset's validation episodes, rolls the policy out once
per seed, and reports the success rate with a 95% interval over seeds, the per-action
latency, and the failed episodes by reason (``optimus_envs.outcome``). ``--expert`` also
runs the TAMP expert from the same states (the paper's OPTIMUS-versus-TAMP comparison);
the planner is not part of ``optimus-policy``, so that flag takes the ``optimus`` command
(``optimus eval --expert``), which shares these flags.
``--gripper-vote`` decides the gripper (the last action dimension of every Optimus env)
by the policy's whole predicted distribution instead of the sampled mode
(``gripper_vote_dim``, common/gmm); ``--most-likely-mode`` acts with the highest-weight
mode instead of a sampled one (``most_likely_mode``). Without either the protocol is the
paper's. A policy without cameras acts on one CPU thread (evaluation/threads). A policy
trained with ``ema_decay`` acts with its weights' moving average (common/ema);
``--no-ema`` acts with its training weights instead, to compare the two on one
checkpoint. ``--workers N`` spreads the episodes over N processes, with the same results
(evaluation/workers). ``--skip N`` starts after the first N validation problems; a
checkpoint picked by ``optimus-select`` is refused on the problems it was picked on
(optimus_policy.selection). Needs ``optimus-policy[sim]``.

The command only parses its flags into an :class:`~optimus_policy.evaluation.EvalConfig`
and calls :func:`~optimus_policy.evaluation.evaluate`, which library callers use directly.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence
from pathlib import Path

from optimus_policy.errors import OptimusPolicyError, exit_with_error
from optimus_policy.evaluation.protocol import CPU_DTYPES, Baseline, EvalConfig, evaluate

EXPERT_NEEDS_OPTIMUS = (
    "--expert runs the TAMP expert, which optimus-policy does not depend on: run "
    "`optimus eval --expert` (the optimus package) with the same flags."
)


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(
        prog="optimus-eval", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--policy", type=Path, default=None, help="checkpoint or training output dir"
    )
    parser.add_argument("--dataset", type=Path, required=True, help="the dataset it was trained on")
    parser.add_argument("--env", default=None, help="check the dataset's env id (optional)")
    parser.add_argument("--episodes", type=int, default=50, help="validation problems")
    parser.add_argument(
        "--skip", type=int, default=0, help="start after this many validation problems"
    )
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    parser.add_argument(
        "--expert",
        action="store_true",
        help="also run the TAMP expert (through `optimus eval`, which has the planner)",
    )
    parser.add_argument(
        "--gripper-vote",
        action="store_true",
        help="decide the gripper by the whole predicted distribution, not the sampled mode",
    )
    parser.add_argument(
        "--most-likely-mode",
        action="store_true",
        help="act with the highest-weight mode (BeT: bin) instead of sampling one",
    )
    parser.add_argument(
        "--no-ema",
        action="store_true",
        help="a policy trained with ema_decay acts with its training weights, not the average",
    )
    parser.add_argument(
        "--cpu-encoder-dtype",
        choices=CPU_DTYPES,
        default=None,
        help="precision of the packed CPU camera trunks (bfloat16: faster on CPUs with native "
        "bf16, features slightly off float32's); default: the checkpoint's, float32",
    )
    parser.add_argument(
        "--cpu-transformer-dtype",
        choices=CPU_DTYPES,
        default=None,
        help="precision of the packed CPU transformer's products (bfloat16: as CPU autocast "
        "trains them, faster on CPUs with native bf16); default: the checkpoint's, float32",
    )
    parser.add_argument("--videos", action="store_true", help="mp4 of every first-seed episode")
    parser.add_argument("--device", default=None)
    parser.add_argument(
        "--workers",
        type=int,
        default=1,
        help="processes to spread the episodes over (same results; quote latency from 1)",
    )
    parser.add_argument("--out", type=Path, default=Path("outputs/eval"))
    return parser


def config_from_args(args: argparse.Namespace) -> EvalConfig:
    """The :class:`EvalConfig` that parsed ``optimus-eval`` flags ask for."""
    return EvalConfig(
        dataset=args.dataset,
        policy=args.policy,
        env=args.env,
        episodes=args.episodes,
        skip=args.skip,
        seeds=args.seeds,
        seed=args.seed,
        gripper_vote=args.gripper_vote,
        most_likely_mode=args.most_likely_mode,
        no_ema=args.no_ema,
        cpu_encoder_dtype=args.cpu_encoder_dtype,
        cpu_transformer_dtype=args.cpu_transformer_dtype,
        videos=args.videos,
        device=args.device,
        workers=args.workers,
        out=args.out,
    )


def run(args: argparse.Namespace, baselines: Sequence[Baseline] = ()) -> int:
    """Evaluate the policy of parsed ``args`` beside ``baselines`` (the root CLI passes the
    TAMP expert's for ``--expert``), write ``eval.json`` and print the table."""
    if args.expert and not baselines:
        raise SystemExit(EXPERT_NEEDS_OPTIMUS)
    if args.policy is None and not args.expert:
        raise SystemExit("Nothing to evaluate: pass --policy and/or --expert.")
    try:
        result = evaluate(config_from_args(args), tuple(baselines))
    except OptimusPolicyError as error:
        exit_with_error("optimus-eval", error)
    path = result.write(args.out / "eval.json")
    print(result.table)
    print(f"Wrote {path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    return run(build_parser().parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
