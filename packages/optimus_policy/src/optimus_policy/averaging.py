"""Checkpoint averaging as a library call: :func:`average` of an :class:`AverageConfig`
writes one policy from the uniform average of a run's saved checkpoints
(``optimus-average``).

    from optimus_policy.averaging import AverageConfig, average
    result = average(AverageConfig(run=Path("outputs/train/stack"), last=3))

Why: a Transformer-GMM's rollout success swings widely between checkpoints of one run.
Small weight changes flip closed-loop decisions: a mixture whose probability of closing
the gripper stays just below one half at the grasp never grasps. Averaging the weights of
several checkpoints along the trajectory (checkpoint averaging, Vaswani et al. 2017;
stochastic weight averaging, Izmailov et al. 2018) removes much of that noise at no
training cost; ``benchmarks/policy_success.py --average-last N`` measures what it gains.

The average is taken in float64 over every floating-point tensor of ``model.safetensors``;
any other tensor (integer buffers) must be equal in all checkpoints. The checkpoints must
come from one model: their configs (policy type, architecture, inputs) and processors
(the dataset statistics) must agree, and the newest checkpoint's files, its training
config included, are copied beside the averaged weights. The result is an
ordinary ``pretrained_model`` directory, which ``optimus-eval`` and ``from_pretrained``
load as they load any checkpoint; ``averaged_from.json`` there records its sources.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from optimus_policy.checkpoints import (
    AVERAGING_RECORD,
    MODEL_FILE,
    pretrained_dir,
    read_config,
    read_weights,
    run_checkpoints,
)
from optimus_policy.errors import CheckpointError, ConfigError

# Config fields that may differ between checkpoints of one run without changing the model.
_RUN_FIELDS = ("pretrained_path",)


def _model_config(directory: Path) -> dict:
    return {k: v for k, v in read_config(directory).items() if k not in _RUN_FIELDS}


def _processor_files(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.glob("policy_*processor*"))}


def average_checkpoints(checkpoints: Sequence[Path], out: Path) -> Path:
    """Write the average of ``checkpoints`` to ``out`` (a ``pretrained_model`` dir)."""
    import torch
    from safetensors.torch import save_file

    if len(checkpoints) < 2:
        raise ConfigError(
            f"Averaging needs at least two checkpoints, got {len(checkpoints)}; pass more, "
            "or evaluate the one as it is."
        )
    sources = [pretrained_dir(Path(c)) for c in checkpoints]
    newest = sources[-1]
    config, processors = _model_config(newest), _processor_files(newest)
    for source in sources[:-1]:
        if _model_config(source) != config:
            raise CheckpointError(
                f"{source} has another config than {newest}: not the same model. Average "
                "only the checkpoints of one run."
            )
        if _processor_files(source) != processors:
            raise CheckpointError(
                f"{source} normalises with other statistics than {newest}; average only the "
                "checkpoints of one run."
            )
    states = [read_weights(source) for source in sources]
    if any(state.keys() != states[-1].keys() for state in states):
        raise CheckpointError(
            "The checkpoints hold different tensors: not the same model. Average only the "
            "checkpoints of one run."
        )
    averaged = {}
    for key, reference in states[-1].items():
        tensors = [state[key] for state in states]
        if any(t.shape != reference.shape for t in tensors):
            raise CheckpointError(
                f"Tensor {key!r} has another shape in some checkpoint: not the same model. "
                "Average only the checkpoints of one run."
            )
        if reference.is_floating_point():
            total = torch.stack([t.to(torch.float64) for t in tensors]).mean(0)
            averaged[key] = total.to(reference.dtype).contiguous()
        elif all(torch.equal(t, reference) for t in tensors):
            averaged[key] = reference
        else:
            raise CheckpointError(
                f"Non-float tensor {key!r} differs between checkpoints, so they cannot be "
                "averaged; average checkpoints of one run, trained with the same buffers."
            )
    if out.exists():
        shutil.rmtree(out)
    shutil.copytree(newest, out, ignore=shutil.ignore_patterns(MODEL_FILE))
    save_file(averaged, out / MODEL_FILE)
    (out / AVERAGING_RECORD).write_text(json.dumps([str(s) for s in sources], indent=2))
    return out


@dataclass
class AverageConfig:
    """What to average: a run's newest ``last`` checkpoints, or the given ``checkpoints``."""

    run: Path | None = None  # a lerobot-train output dir
    checkpoints: tuple[Path, ...] = ()  # checkpoint dirs of one run, newest last
    last: int = 3  # with run: how many, newest
    out: Path | None = None  # the averaged pretrained_model; with run, default RUN/averaged/lastN

    def __post_init__(self) -> None:
        self.run = None if self.run is None else Path(self.run)
        self.checkpoints = tuple(Path(c) for c in self.checkpoints)
        self.out = None if self.out is None else Path(self.out)
        if (self.run is None) == (not self.checkpoints):
            raise ConfigError(
                "Average either a run (--run) or given checkpoints (--checkpoints): pass "
                "exactly one of them."
            )
        if self.run is not None and self.last < 2:
            raise ConfigError(f"--last must be at least 2, got {self.last}.")
        if self.checkpoints and self.out is None:
            raise ConfigError("--checkpoints needs --out: say where the average goes.")


@dataclass(frozen=True)
class AverageResult:
    """The checkpoints averaged (oldest first) and the pretrained directory written."""

    checkpoints: list[Path]
    out: Path


def average(config: AverageConfig) -> AverageResult:
    """Average what ``config`` names into its ``out``."""
    if config.run is not None:
        available = run_checkpoints(config.run)
        if len(available) < config.last:
            raise CheckpointError(
                f"{config.run} has {len(available)} checkpoints, not {config.last}; pass a "
                "smaller --last or save more often (--save-freq)."
            )
        checkpoints = available[-config.last :]
        out = config.out or config.run / "averaged" / f"last{config.last}" / "pretrained_model"
    else:
        assert config.out is not None  # AverageConfig checks it
        checkpoints, out = list(config.checkpoints), config.out
    average_checkpoints(checkpoints, out)
    return AverageResult(checkpoints, out)
