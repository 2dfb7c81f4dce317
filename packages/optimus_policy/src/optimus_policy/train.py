"""Training as a library call: :func:`train` a :class:`TrainConfig`, on LeRobot's own
pipeline with the OPTIMUS defaults.

    from optimus_policy.train import TrainConfig, train
    result = train(TrainConfig(dataset=Path("data/stack"), out=Path("outputs/train/stack"),
                               preset="lowdim", steps=100_000))

:func:`train` runs ``lerobot-train`` in a subprocess (no training loop of ours) and prints
the exact command first, so the run can be reproduced or extended with any LeRobot flag
(:attr:`TrainConfig.lerobot_flags`). The command is ``python -m optimus_policy.lerobot_train``:
LeRobot's own ``lerobot-train`` after a backported LeRobot fix that reads windowed frames
faster per sample and returns the same data (:mod:`optimus_policy.lerobot_backports`;
``benchmarks/train_throughput.py`` measures both). :attr:`TrainConfig.resume` continues a
killed run in place; :attr:`TrainConfig.continue_from` trains a finished run on to
``steps`` in a new ``out``, leaving the shorter one as it was (:func:`continue_run`).

What this adds to plain ``lerobot-train``: plugin discovery of the Optimus policies,
training on the dataset's *train* episodes only (the validation ones stay unseen for
evaluation), the paper's batch size (16), no Hub push and no W&B, and CUDA with bf16
autocast when a GPU is present. The optimiser, schedule and gradient clipping come from
the policy's LeRobot presets. ``optimus-train`` (:mod:`optimus_policy.cli.train`) is a
thin command line over this module.
"""

from __future__ import annotations

import json
import math
import os
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from optimus_policy import POLICY_TYPES
from optimus_policy.checkpoints import (
    CONTINUATION_RECORD,
    TRAIN_CONFIG_FILE,
    checkpoint_step,
    last_checkpoint,
    read_config,
)
from optimus_policy.common.config import PRESETS
from optimus_policy.errors import (
    CheckpointError,
    CheckpointNotFoundError,
    ConfigError,
    DatasetError,
    OutputExistsError,
    TrainingError,
)
from optimus_policy.splits import episode_splits

PAPER_BATCH_SIZE = 16
PAPER_FINAL_LR_RATIO = 0.1  # 1e-4 decays to 1e-5
DEFAULT_SEED = 1000  # LeRobot's own default for --seed
DTYPES = ("float32", "bfloat16", "auto")
LEROBOT_TRAIN = (sys.executable, "-m", "optimus_policy.lerobot_train")


def default_device() -> str:
    import torch

    return "cuda" if torch.cuda.is_available() else "cpu"


def video_backend() -> str:
    """The video decoder for training: torchcodec where it loads, else PyAV.

    torchcodec needs a system FFmpeg; without one, LeRobot's own default logs the loader's
    whole traceback (about 200 lines) on every start before it falls back to PyAV, which
    wheels ship with FFmpeg built in. Choosing up front keeps the output clean.
    """
    import importlib
    import importlib.util

    if importlib.util.find_spec("torchcodec") is None:
        return "pyav"
    try:
        importlib.import_module("torchcodec")
    except (ImportError, OSError, RuntimeError):
        return "pyav"
    return "torchcodec"


def fast_autocast_dtype(device: str) -> str:
    """The autocast precision that trains fastest on ``device``, for ``dtype="auto"``.

    bfloat16 on CUDA, and on a CPU with native bf16 products (AVX-512-BF16 or AMX-BF16),
    where it cuts a ``lowdim`` update at batch 64 well below float32's
    (``benchmarks/train_throughput.py --dtype float32 bfloat16`` measures it). float32 on
    other CPUs, where oneDNN would emulate bf16 with conversions and gain little or lose.
    """
    import torch

    from optimus_policy.common.cpu_features import native_bf16_supported

    if torch.device(device).type == "cuda":
        return "bfloat16"
    return "bfloat16" if native_bf16_supported() else "float32"


def default_num_workers() -> int:
    """Data-loader processes: two, or one on a one-core machine."""
    return min(2, os.cpu_count() or 1)


@dataclass
class TrainConfig:
    """One training run (``optimus-train``'s flags).

    ``resume`` continues the run in ``out`` from its last checkpoint with its saved
    config, and ``continue_from`` trains another run's last checkpoint on to ``steps`` in
    the new ``out`` with that run's saved config: both ignore the other fields but
    ``steps`` (``continue_from``) and ``lerobot_flags``.
    """

    out: Path  # LeRobot's output_dir: new, unless resuming
    dataset: Path | None = None  # the LeRobot dataset root; not needed to resume
    repo_id: str = "optimus/dataset"  # the dataset's LeRobot id
    policy_type: str = "optimus_transformer_gmm"
    preset: str = "30M"
    steps: int = 100_000
    batch_size: int = PAPER_BATCH_SIZE
    decay_steps: int | None = None  # learning-rate decay length; None: the policy's, 100K
    lr: float | None = None  # peak learning rate, decayed to a tenth; None: 1e-4
    device: str | None = None  # cuda or cpu; None: cuda if present
    # Autocast precision of the update; None: bfloat16 on CUDA, float32 on the CPU. "auto"
    # also picks bfloat16 on a CPU with native bf16 products (fast_autocast_dtype).
    dtype: str | None = None
    num_workers: int = field(default_factory=default_num_workers)
    save_freq: int | None = None  # None: a checkpoint at the end only
    log_freq: int = 200
    seed: int = DEFAULT_SEED
    # Policy config fields, as LeRobot's --policy.NAME=VALUE (gmm_min_std, ema_decay, ...).
    policy_options: dict[str, Any] = field(default_factory=dict)
    resume: bool = False
    continue_from: Path | None = None  # a finished run to train on in ``out``
    # Any further lerobot-train flags, passed through as given (after policy_options).
    lerobot_flags: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        self.out = Path(self.out)
        self.dataset = None if self.dataset is None else Path(self.dataset)
        self.continue_from = None if self.continue_from is None else Path(self.continue_from)
        self.lerobot_flags = tuple(self.lerobot_flags)
        if self.resume and self.continue_from is not None:
            raise ConfigError(
                "resume and continue_from are exclusive: resume continues the run in out, "
                "continue_from starts out from another run; pick one."
            )
        if self.dataset is None and not self.starts_from_checkpoint:
            raise ConfigError("A new run needs a dataset (--dataset); pass its root.")
        if self.policy_type not in POLICY_TYPES:
            raise ConfigError(
                f"Unknown policy type {self.policy_type!r}; choose one of {list(POLICY_TYPES)}."
            )
        if self.preset not in PRESETS:
            raise ConfigError(f"Unknown preset {self.preset!r}; choose one of {sorted(PRESETS)}.")
        for name in ("steps", "batch_size", "log_freq"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}.")
        for name in ("decay_steps", "save_freq"):
            if getattr(self, name) is not None and getattr(self, name) < 1:
                raise ConfigError(
                    f"{name} must be at least 1 (or None for the default), got "
                    f"{getattr(self, name)}."
                )
        if self.num_workers < 0:
            raise ConfigError(f"num_workers must be 0 or more, got {self.num_workers}.")
        if self.lr is not None and not (self.lr > 0 and math.isfinite(self.lr)):
            raise ConfigError(f"lr must be a positive finite number, got {self.lr}; try 1e-4.")
        if self.dtype is not None and self.dtype not in DTYPES:
            raise ConfigError(
                f"dtype must be one of {DTYPES} or None (the device's default), got {self.dtype!r}."
            )

    @property
    def starts_from_checkpoint(self) -> bool:
        """Whether the run goes on from a saved checkpoint (``resume``/``continue_from``)."""
        return self.resume or self.continue_from is not None


@dataclass(frozen=True)
class TrainResult:
    """A finished run: its directory, last checkpoint and step, and the command that ran."""

    out: Path
    checkpoint: Path  # out/checkpoints/last/pretrained_model
    step: int
    command: tuple[str, ...]


def _flag_value(value: Any) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def lerobot_train_command(config: TrainConfig) -> list[str]:
    """The ``lerobot-train`` command line of a new run."""
    assert config.dataset is not None  # TrainConfig checks it for a new run
    root = config.dataset.resolve()
    train_episodes = episode_splits(root)["train"]
    if not train_episodes:
        raise DatasetError(
            f"{root} has no train episodes; generate the dataset with optimus-datagen, whose "
            "split keeps most episodes for training."
        )
    device = config.device or default_device()
    command = [
        *LEROBOT_TRAIN,
        "--policy.discover_packages_path=optimus_policy",
        f"--policy.type={config.policy_type}",
        f"--policy.preset={config.preset}",
        f"--policy.device={device}",
        "--policy.push_to_hub=false",
        f"--dataset.repo_id={config.repo_id}",
        f"--dataset.root={root}",
        f"--dataset.episodes=[{','.join(map(str, train_episodes))}]",
        f"--output_dir={config.out.resolve()}",
        f"--steps={config.steps}",
        f"--batch_size={config.batch_size}",
        f"--num_workers={config.num_workers}",
        f"--save_freq={config.save_freq or config.steps}",
        f"--log_freq={config.log_freq}",
        f"--seed={config.seed}",
        "--wandb.enable=false",
        f"--dataset.video_backend={video_backend()}",
    ]
    if config.decay_steps is not None:
        command.append(f"--policy.optimizer_decay_steps={config.decay_steps}")
    if config.dtype is not None:
        dtype = fast_autocast_dtype(device) if config.dtype == "auto" else config.dtype
        command.append(f"--policy.dtype={dtype}")
    if config.lr is not None:
        final_lr = config.lr * PAPER_FINAL_LR_RATIO
        command += [f"--policy.optimizer_lr={config.lr}", f"--policy.optimizer_final_lr={final_lr}"]
    command += [f"--policy.{name}={_flag_value(v)}" for name, v in config.policy_options.items()]
    return command + list(config.lerobot_flags)


def resume_command(out: Path, extra: tuple[str, ...] | list[str] = ()) -> list[str]:
    """``lerobot-train --resume`` from the last checkpoint of ``out``, as LeRobot documents."""
    checkpoint = last_checkpoint(out)
    if checkpoint is None:
        raise CheckpointNotFoundError(
            f"{out} has no checkpoints/last/pretrained_model/{TRAIN_CONFIG_FILE} to resume "
            "from; delete it and start again."
        )
    return [
        *LEROBOT_TRAIN,
        "--policy.discover_packages_path=optimus_policy",
        f"--config_path={checkpoint / TRAIN_CONFIG_FILE}",
        "--resume=true",
        *extra,
    ]


def continue_run(source: Path, out: Path, steps: int) -> Path:
    """Start run dir ``out`` from the last checkpoint of ``source``, to go on to ``steps``.

    Why a copy rather than ``--resume`` in place: a benchmark's run of 40K steps stays what
    it is, and its 80K continuation gets its own directory and checkpoints. LeRobot's resume
    restores the optimiser, scheduler, RNG and data order, and our schedule's length is its
    own (``decay_steps``), not the run's, so the continued run trains as one run of
    ``steps`` would. The copied ``train_config.json`` gets the new ``output_dir`` and
    ``steps``, so that a continuation killed before its first checkpoint resumes with
    ``resume`` alone; ``continued_from.json`` records where it came from.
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
    saved = json.loads(config_path.read_text())
    saved |= {"output_dir": str(out.resolve()), "steps": steps}
    config_path.write_text(json.dumps(saved, indent=4))
    record = {"run": str(source.resolve()), "step": step}
    (out / CONTINUATION_RECORD).write_text(json.dumps(record, indent=2))
    return out


def _trains_lowdim_on_cpu(config: TrainConfig) -> bool:
    """Whether this run (a resumed one as saved) trains the ``lowdim`` preset on the CPU."""
    if config.starts_from_checkpoint:
        checkpoint = last_checkpoint(config.out)
        if checkpoint is None:  # resume_command has already said why
            return False
        saved = read_config(checkpoint)
        return saved.get("preset") == "lowdim" and not str(saved.get("device")).startswith("cuda")
    return config.preset == "lowdim" and (config.device or default_device()) == "cpu"


def train(config: TrainConfig) -> TrainResult:
    """Run ``lerobot-train`` for ``config``; raise :class:`TrainingError` if it fails."""
    if config.continue_from is not None:
        continue_run(config.continue_from, config.out, config.steps)
    if config.starts_from_checkpoint:
        command = resume_command(config.out, config.lerobot_flags)
    else:
        command = lerobot_train_command(config)
    print("Running:", " ".join(shlex.quote(c) for c in command), flush=True)
    env = os.environ | {"HF_HUB_OFFLINE": os.environ.get("HF_HUB_OFFLINE", "1")}
    if _trains_lowdim_on_cpu(config):
        # The lowdim model's matmuls are too small to split between threads
        # (benchmarks/train_throughput.py --threads 1 2 times both), so the second core
        # stays free for the loader workers and for a second run beside this one.
        env.setdefault("OMP_NUM_THREADS", "1")
    returncode = subprocess.run(command, env=env, check=False).returncode
    if returncode != 0:
        raise TrainingError(
            f"lerobot-train exited with status {returncode} training {config.out}; its log "
            "above says why.",
            returncode,
        )
    checkpoint = last_checkpoint(config.out)
    if checkpoint is None:
        raise CheckpointNotFoundError(
            f"lerobot-train finished without saving a checkpoint in {config.out}; check its "
            "--save_freq and output_dir flags."
        )
    return TrainResult(config.out, checkpoint, checkpoint_step(checkpoint), tuple(command))
