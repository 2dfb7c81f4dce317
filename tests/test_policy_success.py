"""benchmarks/policy_success.py: run names, and scoring a run at one of its saved steps."""

import importlib.util
import json
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).parents[1] / "benchmarks"
_spec = importlib.util.spec_from_file_location("policy_success", BENCHMARKS / "policy_success.py")
policy_success = importlib.util.module_from_spec(_spec)
sys.modules["policy_success"] = policy_success  # dataclasses look their module up there
_spec.loader.exec_module(policy_success)


def fake_run(root: Path, steps: list[int], seed: int = 1) -> Path:
    """A LeRobot run directory as lerobot-train leaves it: numbered checkpoints, ``last``."""
    for step in steps:
        checkpoint = root / "checkpoints" / f"{step:06d}"
        (checkpoint / "training_state").mkdir(parents=True)
        (checkpoint / "training_state" / "training_step.json").write_text(
            json.dumps({"step": step})
        )
        (checkpoint / "pretrained_model").mkdir()
        config = {
            "batch_size": 16,
            "optimizer": {"lr": 1e-4},
            "scheduler": {"decay_steps": 100000},
            "policy": {"gmm_min_std": 1e-4, "ema_decay": 0.9999},
            "seed": seed,
        }
        (checkpoint / "pretrained_model" / "train_config.json").write_text(json.dumps(config))
    (root / "checkpoints" / "last").symlink_to(f"{steps[-1]:06d}")
    return root


def test_run_names_carry_only_what_differs_from_the_paper():
    assert policy_success.Recipe().suffix == ""
    assert policy_success.Recipe(seed=1000).suffix == ""  # the default seed finds old runs
    recipe = policy_success.Recipe(ema_decay=0.9999, seed=1)
    assert recipe.suffix == "_ema0.9999_seed1"
    head, tail = policy_success.run_name_parts(
        "optimus_transformer_gmm", Path("data/stack"), "lowdim", recipe, all_steps=False
    )
    assert f"{head}100000{tail}" == "stack_optimus_transformer_gmm_lowdim_100000_ema0.9999_seed1"
    bf16 = policy_success.Recipe(batch_size=64, dtype="bfloat16")
    assert bf16.suffix == "_b64_bfloat16"
    assert policy_success.Recipe(dtype="float32").suffix == ""  # the CPU default


def test_a_run_is_scored_at_a_saved_step_or_fails_naming_the_saved_ones(tmp_path):
    run = fake_run(tmp_path / "run", [5000, 10000, 15000])
    checkpoint = policy_success.saved_checkpoint(run, 10000)
    assert checkpoint == run / "checkpoints" / "010000" / "pretrained_model"
    record = policy_success.training_record(run, checkpoint)
    assert (record["steps"], record["seed"], record["checkpoint"]) == (10000, 1, str(checkpoint))
    last = policy_success.training_record(run)
    assert (last["steps"], last["checkpoint"]) == (15000, None)
    with pytest.raises(SystemExit, match=r"no checkpoint at step 12345; it has \[5000, 10000"):
        policy_success.saved_checkpoint(run, 12345)
