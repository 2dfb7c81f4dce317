"""``optimus-average``: one policy from the uniform average of a run's saved checkpoints.

    optimus-average --run outputs/train/stack --last 3 [--out DIR]
    optimus-average --checkpoints RUN/checkpoints/030000 RUN/checkpoints/040000 --out DIR

Why: a Transformer-GMM's rollout success swings widely between checkpoints of one run
(on Stack, 50 held-out problems, one run: 34% at 15K steps, 16% at 20K, 2% at 25K, 68% at
40K). Small weight changes flip closed-loop decisions: at 25K the mixture's probability
of closing the gripper stayed below one half at the grasp, so it never grasped. Averaging
the weights of several checkpoints along the trajectory (checkpoint averaging, Vaswani et
al. 2017; stochastic weight averaging, Izmailov et al. 2018) removes much of that noise
at no training cost (on that run: 60.7% to 76.0% over 3 seeds, last three checkpoints).

The average is taken in float64 over every floating-point tensor of ``model.safetensors``;
any other tensor (integer buffers) must be equal in all checkpoints. The checkpoints must
come from one model: their configs (policy type, architecture, inputs) and processors
(the dataset statistics) must agree, and the newest checkpoint's files, its training
config included, are copied beside the averaged weights. The result is an
ordinary ``pretrained_model`` directory, which ``optimus-eval`` and ``from_pretrained``
load as they load any checkpoint; ``averaged_from.json`` there records its sources.
"""

from __future__ import annotations

import argparse
import json
import shutil
from collections.abc import Sequence
from pathlib import Path

MODEL_FILE = "model.safetensors"
RECORD_FILE = "averaged_from.json"
# Config fields that may differ between checkpoints of one run without changing the model.
_RUN_FIELDS = ("pretrained_path",)


def pretrained_dir(checkpoint: Path) -> Path:
    """``checkpoint`` itself or its ``pretrained_model`` directory, whichever holds a model."""
    for candidate in (checkpoint / "pretrained_model", checkpoint):
        if (candidate / MODEL_FILE).is_file() and (candidate / "config.json").is_file():
            return candidate
    raise FileNotFoundError(
        f"No {MODEL_FILE} and config.json at {checkpoint} or {checkpoint / 'pretrained_model'};"
        " pass LeRobot checkpoint directories (RUN/checkpoints/STEP)."
    )


def run_checkpoints(run: Path) -> list[Path]:
    """A LeRobot run's numbered checkpoints, oldest first (``last`` is a link to one)."""
    root = run / "checkpoints"
    steps = sorted(p for p in root.glob("[0-9]*") if p.is_dir()) if root.is_dir() else []
    if not steps:
        raise FileNotFoundError(f"{run} has no numbered checkpoints under checkpoints/.")
    return steps


def _model_config(directory: Path) -> dict:
    config = json.loads((directory / "config.json").read_text())
    return {k: v for k, v in config.items() if k not in _RUN_FIELDS}


def _processor_files(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.glob("policy_*processor*"))}


def average_checkpoints(checkpoints: Sequence[Path], out: Path) -> Path:
    """Write the average of ``checkpoints`` to ``out`` (a ``pretrained_model`` dir)."""
    import torch
    from safetensors.torch import load_file, save_file

    if len(checkpoints) < 2:
        raise ValueError(f"Averaging needs at least two checkpoints, got {len(checkpoints)}.")
    sources = [pretrained_dir(Path(c)) for c in checkpoints]
    newest = sources[-1]
    config, processors = _model_config(newest), _processor_files(newest)
    for source in sources[:-1]:
        if _model_config(source) != config:
            raise ValueError(f"{source} has another config than {newest}: not the same model.")
        if _processor_files(source) != processors:
            raise ValueError(
                f"{source} normalises with other statistics than {newest}; average only the "
                "checkpoints of one run."
            )
    states = [load_file(source / MODEL_FILE) for source in sources]
    if any(state.keys() != states[-1].keys() for state in states):
        raise ValueError("The checkpoints hold different tensors: not the same model.")
    averaged = {}
    for key, reference in states[-1].items():
        tensors = [state[key] for state in states]
        if any(t.shape != reference.shape for t in tensors):
            raise ValueError(f"Tensor {key!r} has another shape in some checkpoint.")
        if reference.is_floating_point():
            total = torch.stack([t.to(torch.float64) for t in tensors]).mean(0)
            averaged[key] = total.to(reference.dtype).contiguous()
        elif all(torch.equal(t, reference) for t in tensors):
            averaged[key] = reference
        else:
            raise ValueError(f"Non-float tensor {key!r} differs between checkpoints.")
    if out.exists():
        shutil.rmtree(out)
    shutil.copytree(newest, out, ignore=shutil.ignore_patterns(MODEL_FILE))
    save_file(averaged, out / MODEL_FILE)
    (out / RECORD_FILE).write_text(json.dumps([str(s) for s in sources], indent=2))
    return out


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(
        prog="optimus-average", description=__doc__.splitlines()[0]
    )
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--run", type=Path, help="a lerobot-train output dir")
    source.add_argument(
        "--checkpoints", type=Path, nargs="+", help="checkpoint dirs of one run, newest last"
    )
    parser.add_argument("--last", type=int, default=3, help="with --run: how many, newest")
    parser.add_argument("--out", type=Path, default=None, help="default: RUN/averaged/lastN")
    return parser


def main(argv: list[str] | None = None) -> int:
    return run(build_parser().parse_args(argv))


def run(args: argparse.Namespace) -> int:
    """Average what the parsed ``args`` name and say where the result went."""
    if args.run is not None:
        if args.last < 2:
            raise SystemExit("--last must be at least 2.")
        available = run_checkpoints(args.run)
        if len(available) < args.last:
            raise SystemExit(f"{args.run} has {len(available)} checkpoints, not {args.last}.")
        checkpoints = available[-args.last :]
        out = args.out or args.run / "averaged" / f"last{args.last}" / "pretrained_model"
    else:
        if args.out is None:
            raise SystemExit("--checkpoints needs --out.")
        checkpoints, out = args.checkpoints, args.out
    average_checkpoints(checkpoints, out)
    print(f"Averaged {', '.join(str(c) for c in checkpoints)} into {out}")
    return 0
