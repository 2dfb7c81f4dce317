"""``optimus-eval``: the paper's protocol on held-out TAMP problems.

    optimus-eval --policy outputs/train/stack/checkpoints/last/pretrained_model \\
        --dataset data/stack --episodes 50 --seeds 3 [--expert] [--videos]

Resets the env (the one the dataset was generated in, with the same kwargs) to the
initial simulator states of the dataset's validation episodes, rolls the policy out once
per seed, and reports the success rate with a 95% interval over seeds, the per-action
latency, and the failed episodes by reason (``optimus_envs.outcome``). ``--expert`` also
runs the TAMP expert from the same states (the paper's OPTIMUS-versus-TAMP comparison).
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
"""

from __future__ import annotations

import argparse
import json
import os
from dataclasses import asdict
from pathlib import Path

from optimus_policy.acting import ActingOverrides
from optimus_policy.checkpoints import (
    AVERAGING_RECORD,
    load_policy,
    pretrained_dir,
    selection_record,
)
from optimus_policy.errors import CheckpointError, ConfigError
from optimus_policy.evaluation.compatibility import check_policy_fits_env
from optimus_policy.evaluation.problems import dataset_env_kwargs, validation_problems
from optimus_policy.evaluation.report import Summary, markdown, summarise
from optimus_policy.evaluation.rollout import EpisodeResult
from optimus_policy.evaluation.threads import rollout_threads
from optimus_policy.evaluation.workers import (
    ExpertRunnerSpec,
    PolicyRunner,
    PolicyRunnerSpec,
    RolloutJob,
    run_jobs,
)


def check_not_selected_on(checkpoint: Path, dataset: Path, problems: list) -> dict | None:
    """Refuse to score a checkpoint that ``optimus-select`` picked on any of ``problems``.

    A checkpoint picked as the best on some problems scores high on them by construction,
    so that score would overstate it. Returns the selection record (None if not selected).
    """
    selected = selection_record(checkpoint)
    if selected is None or Path(selected["dataset"]) != Path(dataset).resolve():
        return selected
    reused = sorted({p.episode_index for p in problems} & set(selected["selection_episodes"]))
    if reused:
        raise CheckpointError(
            f"{checkpoint} was selected on validation episodes {reused} of {dataset}, which "
            "this evaluation would score it on too, overstating it. Pass --skip past them, "
            "or select on later episodes (optimus-select --skip, the default leaves the "
            "first 50 to optimus-eval)."
        )
    return selected


def make_env(env_id: str, kwargs: dict, videos: bool):
    try:
        import optimus_envs
    except ImportError as error:
        raise SystemExit(
            "optimus-eval needs the simulator: pip install 'optimus-policy[sim]'."
        ) from error
    return optimus_envs.make(env_id, **kwargs, render_mode="rgb_array" if videos else None)


def _write_videos(results: list[EpisodeResult], directory: Path, name: str) -> list[str]:
    from optimus_envs.video import write_mp4

    paths = []
    for result in results:
        if result.frames:
            outcome = "success" if result.success else "failure"
            path = (
                directory / f"{name}_episode{result.episode_index}_seed{result.seed}_{outcome}.mp4"
            )
            paths.append(str(write_mp4(result.frames, path)))
            result.frames.clear()
    return paths


def evaluate(args: argparse.Namespace) -> dict:
    if args.workers < 1:
        raise ConfigError(f"--workers must be at least 1, got {args.workers}.")
    env_id, env_kwargs = dataset_env_kwargs(args.dataset)
    if args.env is not None and args.env != env_id:
        raise ConfigError(
            f"{args.dataset} was generated in {env_id}, not {args.env}; drop --env or pass "
            "the dataset of that env."
        )
    problems = validation_problems(args.dataset, args.episodes, skip=args.skip)
    seeds = list(range(args.seed, args.seed + args.seeds))
    report: dict = {
        "env_id": env_id,
        "dataset": str(args.dataset),
        "episodes": len(problems),
        "skip": args.skip,
        "seeds": seeds,
        "summaries": [],
        "videos": [],
    }
    summaries: list[Summary] = []
    jobs = [
        RolloutJob(problem.episode_index, seed, problem.sim_state, args.videos and seed == seeds[0])
        for seed in seeds
        for problem in problems
    ]
    report["workers"] = args.workers
    if args.policy is not None:
        checkpoint = pretrained_dir(args.policy)
        selected = check_not_selected_on(checkpoint, args.dataset, problems)
        overrides = ActingOverrides(
            args.gripper_vote,
            args.most_likely_mode,
            args.no_ema,
            args.cpu_encoder_dtype,
            args.cpu_transformer_dtype,
        )
        loaded = load_policy(args.policy, args.device, overrides)
        config = loaded.config
        env = make_env(env_id, env_kwargs, args.videos)
        check_policy_fits_env(config.input_features, env.observation_space, env_id)
        spec = PolicyRunnerSpec(
            args.policy, args.device, overrides, env_id, env_kwargs, args.videos
        )
        local = PolicyRunner(loaded, env)
        with rollout_threads(config.device, bool(config.camera_keys)) as threads:
            threads = max(1, threads // args.workers)
            results = run_jobs(spec, jobs, args.workers, threads, "policy", local)
        report["videos"] += _write_videos(results, args.out / "videos", config.type)
        env.close()
        report["torch_threads"] = threads
        # Only CPU rollouts of camera policies run the packed trunk whose precision this is.
        on_cpu = str(config.device).startswith("cpu")
        cpu_trunk_dtype = config.cpu_encoder_dtype if config.camera_keys and on_cpu else None
        uses_plan = config.uses_observation_transformer and config.pack_cpu_transformer
        cpu_transformer_dtype = config.cpu_transformer_dtype if uses_plan and on_cpu else None
        variant = ", all steps" if getattr(config, "supervise_all_steps", False) else ""
        variant += ", gripper vote" if args.gripper_vote else ""
        variant += ", most likely mode" if config.most_likely_mode else ""
        if config.ema_decay is not None:
            variant += f", EMA {config.ema_decay:g}" if config.act_with_ema else ", no EMA"
        if cpu_trunk_dtype not in (None, "float32"):
            variant += f", {cpu_trunk_dtype} CPU trunk"
        if cpu_transformer_dtype not in (None, "float32"):
            variant += f", {cpu_transformer_dtype} CPU transformer"
        averaged = checkpoint / AVERAGING_RECORD
        if averaged.is_file():  # written by optimus-average
            variant += f", {len(json.loads(averaged.read_text()))} checkpoints averaged"
        if selected is not None:
            variant += f", selected at step {selected['step']}"
        summaries.append(summarise(f"{config.type} ({config.preset}{variant})", results))
        report["policy"] = str(checkpoint)
        report["selected_from"] = selected
        report["gripper_vote"] = args.gripper_vote
        report["most_likely_mode"] = config.most_likely_mode
        report["ema_decay"] = config.ema_decay if config.act_with_ema else None
        report["cpu_encoder_dtype"] = cpu_trunk_dtype
        report["cpu_transformer_dtype"] = cpu_transformer_dtype
        report["episode_results"] = [
            {
                "episode": r.episode_index,
                "seed": r.seed,
                "success": r.success,
                "steps": r.steps,
                "failure": r.failure,
                "gripper_changes": r.gripper_changes,
                "opens_away_from_support": r.opens_away_from_support,
            }
            for r in results
        ]
    if args.expert:
        state_kwargs = dict(env_kwargs, obs_type="state")
        state_kwargs.pop("camera_names", None)
        state_kwargs.pop("image_size", None)
        spec = ExpertRunnerSpec(env_id, state_kwargs, args.videos)
        results = run_jobs(spec, jobs, args.workers, 1, "TAMP expert")
        report["videos"] += _write_videos(results, args.out / "videos", "tamp_expert")
        summaries.append(summarise("TAMP expert", results))
    report["summaries"] = [asdict(s) for s in summaries]
    report["table"] = markdown(summaries)
    return report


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
    parser.add_argument("--expert", action="store_true", help="also run the TAMP expert")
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
        choices=("float32", "bfloat16"),
        default=None,
        help="precision of the packed CPU camera trunks (bfloat16: faster on CPUs with native "
        "bf16, features within ~1%%); default: the checkpoint's, float32",
    )
    parser.add_argument(
        "--cpu-transformer-dtype",
        choices=("float32", "bfloat16"),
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


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    return run(build_parser().parse_args(argv))


def run(args: argparse.Namespace) -> int:
    """Evaluate, write ``eval.json`` and print the table."""
    if args.policy is None and not args.expert:
        raise SystemExit("Nothing to evaluate: pass --policy and/or --expert.")
    report = evaluate(args)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "eval.json").write_text(json.dumps(report, indent=2))
    print(report["table"])
    print(f"Wrote {args.out / 'eval.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
