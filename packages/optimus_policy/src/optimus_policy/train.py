"""``optimus-train``: LeRobot's own training pipeline with the OPTIMUS defaults.

    optimus-train --dataset data/stack --policy optimus_transformer_gmm --preset lowdim \\
        --steps 100000 --out outputs/train/stack_lowdim

It runs ``lerobot-train`` (no training loop of ours) and prints the exact command, so the
run can be reproduced or extended with any LeRobot flag (``--`` passes the rest through).
The command is ``python -m optimus_policy.lerobot_train``: LeRobot's own ``lerobot-train``
after a backported LeRobot fix that reads windowed frames about 9x faster per sample
(:mod:`optimus_policy.lerobot_backports`).
``--resume`` continues a killed run in place; ``--continue-from SHORTER_RUN --steps N``
trains a finished run on to ``N`` steps in a new ``--out``, leaving the shorter one as it was.
What this wrapper adds: plugin discovery of the Optimus policies, training on the dataset's
*train* episodes only (the validation ones stay unseen for ``optimus-eval``), the paper's
batch size (16), no Hub push and no W&B, and CUDA with bf16 autocast when a GPU is present.
The optimiser, schedule and gradient clipping come from the policy's LeRobot presets.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from optimus_policy import POLICY_TYPES
from optimus_policy.checkpoints import (
    CONTINUATION_RECORD,
    TRAIN_CONFIG_FILE,
    checkpoint_step,
    last_checkpoint,
    read_config,
)
from optimus_policy.errors import (
    CheckpointError,
    CheckpointNotFoundError,
    DatasetError,
    OutputExistsError,
)
from optimus_policy.splits import episode_splits

PAPER_BATCH_SIZE = 16
PAPER_FINAL_LR_RATIO = 0.1  # 1e-4 decays to 1e-5
DEFAULT_SEED = 1000  # LeRobot's own default for --seed


def default_device() -> str:
    import torch

    return "cuda" if torch.cuda.is_available() else "cpu"


def fast_autocast_dtype(device: str) -> str:
    """The autocast precision that trains fastest on ``device``, for ``--dtype auto``.

    bfloat16 on CUDA, and on a CPU with native bf16 products (AVX-512-BF16 or AMX-BF16):
    there it cut a ``lowdim`` update at batch 64 from 0.233 to 0.089 s
    (``benchmarks/results/train_throughput_lowdim_bf16``). float32 on other CPUs, where
    oneDNN would emulate bf16 with conversions and gain little or lose.
    """
    import torch

    from optimus_policy.common.cpu_features import native_bf16_supported

    if torch.device(device).type == "cuda":
        return "bfloat16"
    return "bfloat16" if native_bf16_supported() else "float32"


def lerobot_train_command(args: argparse.Namespace, extra: list[str]) -> list[str]:
    root = args.dataset.resolve()
    train_episodes = episode_splits(root)["train"]
    if not train_episodes:
        raise DatasetError(
            f"{root} has no train episodes; generate the dataset with optimus-datagen, whose "
            "split keeps most episodes for training."
        )
    device = args.device or default_device()
    command = [
        sys.executable,
        "-m",
        "optimus_policy.lerobot_train",
        "--policy.discover_packages_path=optimus_policy",
        f"--policy.type={args.policy}",
        f"--policy.preset={args.preset}",
        f"--policy.device={device}",
        "--policy.push_to_hub=false",
        f"--dataset.repo_id={args.repo_id}",
        f"--dataset.root={root}",
        f"--dataset.episodes=[{','.join(map(str, train_episodes))}]",
        f"--output_dir={args.out.resolve()}",
        f"--steps={args.steps}",
        f"--batch_size={args.batch_size}",
        f"--num_workers={args.num_workers}",
        f"--save_freq={args.save_freq or args.steps}",
        f"--log_freq={args.log_freq}",
        f"--seed={args.seed}",
        "--wandb.enable=false",
    ]
    if args.decay_steps is not None:
        command.append(f"--policy.optimizer_decay_steps={args.decay_steps}")
    if args.dtype is not None:
        dtype = fast_autocast_dtype(device) if args.dtype == "auto" else args.dtype
        command.append(f"--policy.dtype={dtype}")
    if args.lr is not None:
        final_lr = args.lr * PAPER_FINAL_LR_RATIO
        command += [f"--policy.optimizer_lr={args.lr}", f"--policy.optimizer_final_lr={final_lr}"]
    return command + extra


def continue_run(source: Path, out: Path, steps: int) -> Path:
    """Start run dir ``out`` from the last checkpoint of ``source``, to go on to ``steps``.

    Why a copy rather than ``--resume`` in place: a benchmark's run of 40K steps stays what
    it is, and its 80K continuation gets its own directory and checkpoints. LeRobot's resume
    restores the optimiser, scheduler, RNG and data order, and our schedule's length is its
    own (``decay_steps``), not the run's, so the continued run trains as one run of
    ``steps`` would. The copied ``train_config.json`` gets the new ``output_dir`` and
    ``steps``, so that a continuation killed before its first checkpoint resumes with
    ``--resume`` alone; ``continued_from.json`` records where it came from.
    """
    checkpoint = last_checkpoint(source)
    if checkpoint is None:
        raise CheckpointNotFoundError(
            f"{source} has no checkpoints/last/pretrained_model/{TRAIN_CONFIG_FILE} to "
            "continue; pass a run that saved a checkpoint."
        )
    step = checkpoint_step(checkpoint)
    if steps <= step:
        raise CheckpointError(f"{source} is already at step {step}; give --steps above it.")
    if out.exists() and any(out.iterdir()):
        raise OutputExistsError(f"{out} is not empty; continue into a new --out, or --resume it.")
    step_dir = checkpoint.parent.resolve()
    copied = out / "checkpoints" / step_dir.name
    shutil.copytree(step_dir, copied)
    (out / "checkpoints" / "last").symlink_to(step_dir.name)
    config_path = copied / "pretrained_model" / TRAIN_CONFIG_FILE
    config = json.loads(config_path.read_text())
    config |= {"output_dir": str(out.resolve()), "steps": steps}
    config_path.write_text(json.dumps(config, indent=4))
    record = {"run": str(source.resolve()), "step": step}
    (out / CONTINUATION_RECORD).write_text(json.dumps(record, indent=2))
    return out


def resume_command(out: Path, extra: list[str]) -> list[str]:
    """``lerobot-train --resume`` from the last checkpoint of ``out``, as LeRobot documents."""
    checkpoint = last_checkpoint(out)
    if checkpoint is None:
        raise CheckpointNotFoundError(
            f"{out} has no checkpoints/last/pretrained_model/{TRAIN_CONFIG_FILE} to resume "
            "from; delete it and start again."
        )
    return [
        sys.executable,
        "-m",
        "optimus_policy.lerobot_train",
        "--policy.discover_packages_path=optimus_policy",
        f"--config_path={checkpoint / 'train_config.json'}",
        "--resume=true",
        *extra,
    ]


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0 or value == float("inf"):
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
    parser.add_argument("--num-workers", type=int, default=min(2, os.cpu_count() or 1))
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


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    extra = argv[argv.index("--") + 1 :] if "--" in argv else []
    own = argv[: argv.index("--")] if "--" in argv else argv
    return run(build_parser().parse_args(own), extra)


def _trains_lowdim_on_cpu(args: argparse.Namespace) -> bool:
    """Whether this run (a resumed one as saved) trains the ``lowdim`` preset on the CPU."""
    if args.resume or args.continue_from:
        checkpoint = last_checkpoint(args.out)
        if checkpoint is None:  # resume_command has already said why
            return False
        config = read_config(checkpoint)
        return config.get("preset") == "lowdim" and not str(config.get("device")).startswith("cuda")
    return args.preset == "lowdim" and (args.device or default_device()) == "cpu"


def run(args: argparse.Namespace, extra: list[str]) -> int:
    """Run ``lerobot-train`` for parsed ``args`` plus ``extra`` LeRobot flags."""
    if args.continue_from is not None:
        continue_run(args.continue_from, args.out, args.steps)
    resuming = args.resume or args.continue_from is not None
    command = resume_command(args.out, extra) if resuming else lerobot_train_command(args, extra)
    printable = [shlex.quote(c) for c in command]
    print("Running:", " ".join(printable), flush=True)
    env = os.environ | {"HF_HUB_OFFLINE": os.environ.get("HF_HUB_OFFLINE", "1")}
    if _trains_lowdim_on_cpu(args):
        # The lowdim model's matmuls are too small to split (train_throughput.py: 0.111 s
        # per update on one thread, 0.116 on two), so the second core stays free for the
        # loader workers and for a second run beside this one.
        env.setdefault("OMP_NUM_THREADS", "1")
    return subprocess.run(command, env=env, check=False).returncode


if __name__ == "__main__":
    raise SystemExit(main())
