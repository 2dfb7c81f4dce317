"""The README's main job end to end, at toy scale: TAMP video, TAMP data, training, evaluation."""

import json

import av
import pytest
from PIL import Image

from optimus_cli.main import main as optimus_main
from optimus_policy.splits import episode_splits
from optimus_policy.train import fast_autocast_dtype


def test_quickstart_runs_datagen_training_and_evaluation(tmp_path, capsys):
    argv = ["quickstart", "--out", str(tmp_path), "--num-demos", "3", "--steps", "2"]
    assert optimus_main([*argv, "--eval-seeds", "1", "--workers", "1"]) == 0

    summary = json.loads((tmp_path / "rollout" / "summary.json").read_text())
    assert summary["success"] and summary["policy"] == "tamp"
    with av.open(str(tmp_path / "rollout" / "rollout.mp4")) as container:
        frames = sum(1 for _ in container.decode(video=0))
    assert frames == summary["steps"] + 1
    assert Image.open(tmp_path / "rollout" / "contact_sheet.png").width == 4 * 640

    splits = episode_splits(tmp_path / "dataset")
    assert len(splits["train"]) == 2 and len(splits["validation"]) == 1
    checkpoint = tmp_path / "train" / "checkpoints" / "last" / "pretrained_model"
    assert (checkpoint / "model.safetensors").exists()

    report = json.loads((tmp_path / "eval" / "eval.json").read_text())
    names = [s["name"] for s in report["summaries"]]
    assert names == ["optimus_transformer_gmm (lowdim, EMA 0.9999)", "TAMP expert"]
    config = json.loads((checkpoint / "config.json").read_text())
    assert config["gmm_min_std"] == 0.01 and config["ema_decay"] == 0.9999
    # The CPU recipe: batch 64, 2e-4 decayed over the run, the device's fast autocast.
    assert config["optimizer_lr"] == 2e-4 and config["optimizer_decay_steps"] == 2
    assert config["dtype"] == fast_autocast_dtype("cpu")
    train_config = json.loads((checkpoint / "train_config.json").read_text())
    assert train_config["batch_size"] == 64
    assert report["summaries"][1]["success_mean"] == 1.0
    times = json.loads((tmp_path / "timings.json").read_text())
    phases = ["TAMP expert video", "TAMP data generation", "training", "evaluation"]
    assert list(times) == phases and all(seconds > 0 for seconds in times.values())
    out = capsys.readouterr().out
    assert "kept (requested)" in out and "TAMP expert" in out and "latency per action" in out
    assert "| evaluation |" in out and "| total |" in out


def test_quickstart_refuses_a_non_positive_episode_count(tmp_path):
    argv = ["quickstart", "--out", str(tmp_path), "--eval-episodes", "0"]
    with pytest.raises(SystemExit, match="--eval-episodes must be at least 1"):
        optimus_main(argv)
    assert not (tmp_path / "rollout").exists()  # refused before any work


def test_the_paper_recipe_is_the_paper_s_and_refuses_recipe_flags(tmp_path):
    from optimus_cli.quickstart import TrainingRecipe
    from optimus_policy.train import TrainConfig

    run = {"out": tmp_path / "train", "dataset": tmp_path / "dataset", "steps": 2}
    assert TrainingRecipe.paper().train_config(**run) == TrainConfig(batch_size=16, **run)
    argv = ["quickstart", "--out", str(tmp_path), "--paper-recipe", "--batch-size", "64"]
    with pytest.raises(SystemExit, match="drop --batch-size or drop --paper-recipe"):
        optimus_main(argv)
    assert not (tmp_path / "rollout").exists()


@pytest.mark.parametrize(
    ("flag", "value"),
    [
        ("--batch-size", "0"),
        ("--lr", "nan"),
        ("--decay-steps", "0"),
        ("--gmm-min-std", "0"),
        ("--ema-decay", "1"),
    ],
)
def test_quickstart_refuses_a_bad_recipe_before_any_work(tmp_path, flag, value):
    with pytest.raises(SystemExit, match=f"{flag} must be"):
        optimus_main(["quickstart", "--out", str(tmp_path), flag, value])
    assert not (tmp_path / "rollout").exists()
