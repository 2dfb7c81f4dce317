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
