"""Checkpoints: where a run keeps them, what they record, which weights they act with, and
how a policy is loaded from one. Every other module goes through this one.

A ``lerobot-train`` run directory holds::

    RUN/checkpoints/STEP/pretrained_model/   config.json, model.safetensors,
                                             train_config.json, the processors
    RUN/checkpoints/STEP/training_state/     training_step.json, optimiser, RNG
    RUN/checkpoints/last -> STEP

A *pretrained* directory (``pretrained_model``) is what LeRobot's ``from_pretrained``
loads. Our tools add records beside its files: ``selected_from.json`` (``optimus-select``
picked it), ``averaged_from.json`` (``optimus-average`` made it), and a run continued with
``optimus train --continue-from`` has ``RUN/continued_from.json``.

EMA weights: a policy trained with ``ema_decay`` saves the moving average of its weights
in ``model.safetensors`` too, as buffers under ``ema.`` beside the training weights
(:mod:`optimus_policy.common.ema`). ``act_with_ema`` in ``config.json`` says which of the
two it acts with; :func:`load_policy` can override it (``--no-ema``) and
:func:`copy_checkpoint` can fix it in a copy, and :func:`acting_weights` reads either set
without building the policy.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from optimus_policy.errors import CheckpointError, CheckpointNotFoundError

if TYPE_CHECKING:
    import torch
    from lerobot.policies.pretrained import PreTrainedPolicy
    from lerobot.processor import PolicyProcessorPipeline

    from optimus_policy.acting import ActingOverrides
    from optimus_policy.common.config import OptimusPolicyConfig

MODEL_FILE = "model.safetensors"
CONFIG_FILE = "config.json"
TRAIN_CONFIG_FILE = "train_config.json"
SELECTION_RECORD = "selected_from.json"
AVERAGING_RECORD = "averaged_from.json"
CONTINUATION_RECORD = "continued_from.json"
STEP_FILE = Path("training_state") / "training_step.json"
WEIGHTS = ("ema", "training")
EMA_PREFIX = "ema."


# --- paths ------------------------------------------------------------------------------
def pretrained_dir(path: Path) -> Path:
    """The pretrained directory that ``path`` names: ``path`` itself, its
    ``pretrained_model`` (a checkpoint, ``RUN/checkpoints/STEP``), or its last checkpoint's
    (a run directory), whichever holds ``config.json`` and ``model.safetensors``."""
    path = Path(path)
    candidates = (
        path,
        path / "pretrained_model",
        path / "checkpoints" / "last" / "pretrained_model",
    )
    for candidate in candidates:
        if (candidate / CONFIG_FILE).is_file() and (candidate / MODEL_FILE).is_file():
            return candidate
    for candidate in candidates:
        if (candidate / CONFIG_FILE).is_file():
            raise CheckpointNotFoundError(
                f"{candidate} has {CONFIG_FILE} but no {MODEL_FILE}: the checkpoint was not "
                "saved completely (a run killed while saving?). Use another checkpoint of the "
                "run (RUN/checkpoints/STEP), or train again."
            )
    raise CheckpointNotFoundError(
        f"No policy checkpoint at {path}: no {CONFIG_FILE} and {MODEL_FILE} there, in its "
        "pretrained_model/ or in its checkpoints/last/pretrained_model/. Pass a "
        "pretrained_model directory, a checkpoint directory (RUN/checkpoints/STEP) or a "
        "lerobot-train output directory."
    )


def last_checkpoint(run: Path) -> Path | None:
    """The ``checkpoints/last/pretrained_model`` of a run directory, if it saved one."""
    path = Path(run) / "checkpoints" / "last" / "pretrained_model"
    return path if (path / TRAIN_CONFIG_FILE).exists() else None


def run_checkpoints(run: Path) -> list[Path]:
    """A run's numbered checkpoint directories, oldest first (``last`` links to one)."""
    root = Path(run) / "checkpoints"
    steps = sorted(p for p in root.glob("[0-9]*") if p.is_dir()) if root.is_dir() else []
    if not steps:
        raise CheckpointNotFoundError(
            f"{run} has no numbered checkpoints under checkpoints/; pass a lerobot-train "
            "output directory that saved at least one (--save-freq)."
        )
    return steps


# --- metadata ---------------------------------------------------------------------------
def checkpoint_step(pretrained: Path) -> int:
    """The optimiser step a checkpoint's pretrained directory was saved at."""
    state = Path(pretrained).parent / STEP_FILE
    if not state.is_file():
        raise CheckpointNotFoundError(
            f"{pretrained} has no {STEP_FILE} beside it, so its training step is unknown; "
            "pass a lerobot-train checkpoint (RUN/checkpoints/STEP/pretrained_model)."
        )
    return int(json.loads(state.read_text())["step"])


def read_config(pretrained: Path) -> dict[str, Any]:
    """The policy config a pretrained directory saved (``config.json``), as JSON."""
    return json.loads((Path(pretrained) / CONFIG_FILE).read_text())


def read_train_config(pretrained: Path) -> dict[str, Any]:
    """The ``lerobot-train`` config a checkpoint saved (``train_config.json``), as JSON."""
    path = Path(pretrained) / TRAIN_CONFIG_FILE
    if not path.is_file():
        raise CheckpointNotFoundError(
            f"{pretrained} has no {TRAIN_CONFIG_FILE}: not saved by lerobot-train; pass "
            "RUN/checkpoints/STEP/pretrained_model."
        )
    return json.loads(path.read_text())


def _record(path: Path) -> Any:
    return json.loads(path.read_text()) if path.is_file() else None


def selection_record(pretrained: Path) -> dict | None:
    """What ``optimus-select`` recorded in a pretrained directory it wrote; None otherwise."""
    return _record(Path(pretrained) / SELECTION_RECORD)


def averaging_record(pretrained: Path) -> list[str] | None:
    """The sources ``optimus-average`` recorded in a directory it wrote; None otherwise."""
    return _record(Path(pretrained) / AVERAGING_RECORD)


def continuation_record(run: Path) -> dict | None:
    """Where ``optimus train --continue-from`` started ``run`` (run and step); None if not."""
    return _record(Path(run) / CONTINUATION_RECORD)


@dataclass(frozen=True)
class CheckpointInfo:
    """What a pretrained directory says about itself, without loading the weights."""

    path: Path  # the pretrained directory
    policy_type: str
    preset: str | None
    ema_decay: float | None  # None: trained without a weight EMA
    act_with_ema: bool  # as saved; only meaningful with an EMA
    step: int | None  # None where no training_state is beside it (an averaged policy)
    selected_from: dict | None
    averaged_from: list[str] | None

    @property
    def has_ema(self) -> bool:
        return self.ema_decay is not None

    @property
    def acting_weights(self) -> str:
        """``"ema"`` or ``"training"``: the weights the checkpoint acts with as saved."""
        return "ema" if self.has_ema and self.act_with_ema else "training"


def checkpoint_info(path: Path) -> CheckpointInfo:
    """The :class:`CheckpointInfo` of the pretrained directory ``path`` names."""
    pretrained = pretrained_dir(path)
    config = read_config(pretrained)
    step_file = pretrained.parent / STEP_FILE
    return CheckpointInfo(
        path=pretrained,
        policy_type=config["type"],
        preset=config.get("preset"),
        ema_decay=config.get("ema_decay"),
        act_with_ema=bool(config.get("act_with_ema", True)),
        step=int(json.loads(step_file.read_text())["step"]) if step_file.is_file() else None,
        selected_from=selection_record(pretrained),
        averaged_from=averaging_record(pretrained),
    )


# --- weights ----------------------------------------------------------------------------
def _damaged(path: Path, error: Exception) -> CheckpointError:
    return CheckpointError(
        f"{path} cannot be read ({error}): the file is damaged or was cut off while saving. "
        "Use another checkpoint of the run (RUN/checkpoints/STEP), or copy it again from "
        "where it was trained."
    )


def check_weights(pretrained: Path) -> None:
    """Raise :class:`CheckpointError` unless ``model.safetensors`` reads whole.

    Reads the header only: safetensors checks that it covers the whole file, so a file
    cut short fails here rather than deep inside ``from_pretrained``.
    """
    from safetensors import safe_open

    path = Path(pretrained) / MODEL_FILE
    try:
        with safe_open(str(path), "pt") as weights:
            weights.keys()
    except Exception as error:  # SafetensorError, which safetensors does not export
        raise _damaged(path, error) from error


def read_weights(pretrained: Path) -> dict[str, torch.Tensor]:
    """Every tensor of ``model.safetensors``: the training weights, and an EMA's averages
    under ``ema.``."""
    from safetensors.torch import load_file

    path = Path(pretrained) / MODEL_FILE
    if not path.is_file():
        pretrained_dir(pretrained)  # raises, naming what is missing
    try:
        return load_file(path)
    except Exception as error:
        raise _damaged(path, error) from error


def weights_hash(pretrained: Path) -> str:
    """A short hash of ``model.safetensors``: results keyed by it are of these weights."""
    digest = hashlib.sha256()
    with open(Path(pretrained) / MODEL_FILE, "rb") as file:
        while block := file.read(1 << 22):
            digest.update(block)
    return digest.hexdigest()[:16]


def acting_weights(path: Path, weights: str | None = None) -> dict[str, torch.Tensor]:
    """The state dict a checkpoint acts with, read from its file without building the policy.

    ``weights`` is ``"ema"`` (each averaged parameter replaced by its average), ``"training"``
    or None (the checkpoint's own ``act_with_ema``). The ``ema.`` buffers are left out;
    unaveraged tensors (BatchNorm statistics, constants) are the same in both.
    """
    from optimus_policy.common.ema import buffer_name

    info = checkpoint_info(path)
    weights = info.acting_weights if weights is None else weights
    if weights not in WEIGHTS:
        raise CheckpointError(f"weights must be 'ema' or 'training', got {weights!r}.")
    if weights == "ema" and not info.has_ema:
        raise CheckpointError(
            f"{info.path} was trained without an EMA of its weights; read its training weights."
        )
    state = read_weights(info.path)
    own = {k: v for k, v in state.items() if not k.startswith(EMA_PREFIX)}
    if weights == "training":
        return own
    return {k: state.get(EMA_PREFIX + buffer_name(k), v) for k, v in own.items()}


def _link_or_copy(source: str, destination: str) -> None:
    try:
        os.link(source, destination)
    except OSError:  # another filesystem, or one without hard links
        shutil.copy2(source, destination)


def copy_checkpoint(source: Path, out: Path, *, act_with_ema: bool | None = None) -> Path:
    """Copy the pretrained directory ``source`` to ``out`` (a new directory), its files
    hard-linked where the filesystem allows, and fix which weights it acts with.

    ``config.json`` is written afresh, not linked, so the source stays as it was; with an
    EMA, ``act_with_ema`` sets its field. A ``selected_from.json`` is not copied: the copy
    records its own origin, if any.
    """
    source = Path(source)
    ignored = shutil.ignore_patterns(CONFIG_FILE, SELECTION_RECORD)
    shutil.copytree(source, out, ignore=ignored, copy_function=_link_or_copy)
    config = read_config(source)
    if act_with_ema is not None and config.get("ema_decay") is not None:
        config["act_with_ema"] = act_with_ema
    (out / CONFIG_FILE).write_text(json.dumps(config, indent=4))
    return out


# --- loading ----------------------------------------------------------------------------
@dataclass
class LoadedPolicy:
    """A policy built from a checkpoint, with the processors saved beside it."""

    policy: PreTrainedPolicy
    preprocessor: PolicyProcessorPipeline
    postprocessor: PolicyProcessorPipeline
    config: OptimusPolicyConfig
    checkpoint: Path  # the pretrained directory it came from


def load_policy(
    path: Path, device: str | None = None, overrides: ActingOverrides | None = None
) -> LoadedPolicy:
    """Build the policy (in eval mode) and its processors from the checkpoint ``path`` names.

    ``device`` replaces the saved one; ``overrides`` change how it acts (``--no-ema``
    acts with the training weights of a policy trained with an EMA, and so on) before the
    policy is built, so that every rollout worker builds the same one.
    """
    from lerobot.configs import PreTrainedConfig
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    import optimus_policy  # noqa: F401  (registers the policy types)
    from optimus_policy.acting import ActingOverrides

    checkpoint = pretrained_dir(path)
    check_weights(checkpoint)
    config = PreTrainedConfig.from_pretrained(checkpoint)
    if device is not None:
        config.device = device
    (overrides or ActingOverrides()).apply(config, checkpoint)
    policy = get_policy_class(config.type).from_pretrained(checkpoint, config=config)
    policy.eval()
    preprocessor, postprocessor = make_pre_post_processors(
        config,
        pretrained_path=str(checkpoint),
        preprocessor_overrides={"device_processor": {"device": config.device}},
    )
    return LoadedPolicy(policy, preprocessor, postprocessor, config, checkpoint)
