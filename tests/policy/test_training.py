"""Training with LeRobot: overfitting a tiny dataset, ``lerobot-train`` for every type, and
``train(TrainConfig)`` as a library call and through ``optimus-train``/``optimus train``."""

import json
import os
import subprocess
import sys

import pytest
import torch
from lerobot.datasets.factory import resolve_delta_timestamps
from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata
from lerobot.policies.factory import make_policy, make_pre_post_processors

from optimus_policy import POLICY_TYPES
from optimus_policy.checkpoints import checkpoint_step, last_checkpoint
from optimus_policy.errors import ConfigError, TrainingError
from optimus_policy.train import TrainConfig, TrainResult, continue_run, train
from optimus_policy.transformer_gmm.configuration_transformer_gmm import OptimusTransformerGMMConfig

from .synthetic import write_dataset


@pytest.fixture(scope="module")
def state_dataset(tmp_path_factory):
    return write_dataset(tmp_path_factory.mktemp("state") / "data", episodes=3, length=24)


@pytest.fixture(scope="module")
def camera_dataset(tmp_path_factory):
    return write_dataset(tmp_path_factory.mktemp("cams") / "data", episodes=2, length=12, cameras=2)


def test_a_tiny_dataset_is_overfit(state_dataset):
    """LeRobot's factories, data and processors; the policy learns the actions exactly."""
    torch.manual_seed(0)
    meta = LeRobotDatasetMetadata("test/synthetic", root=state_dataset)
    # The lowdim architecture, narrowed so that 400 full-batch steps take seconds.
    config = OptimusTransformerGMMConfig(
        preset="lowdim", device="cpu", dropout=0.0, num_layers=2, num_heads=4, embed_dim=64
    )
    policy = make_policy(config, ds_meta=meta)
    preprocessor, _ = make_pre_post_processors(config, dataset_stats=meta.stats)
    dataset = LeRobotDataset(
        "test/synthetic",
        root=state_dataset,
        delta_timestamps=resolve_delta_timestamps(config, meta),
    )
    loader = torch.utils.data.DataLoader(dataset, batch_size=len(dataset), shuffle=False)
    batch = preprocessor(next(iter(loader)))
    optimizer = torch.optim.AdamW(policy.parameters(), lr=3e-4)
    policy.train()
    for _ in range(400):
        loss, _ = policy(batch)
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), 1.0)  # as lerobot-train does
        optimizer.step()
    policy.eval()
    with torch.no_grad():
        params = policy.head(policy.transformer(policy.inputs(batch))[:, -1])
        best = params.means.gather(
            1, params.logits.argmax(-1)[:, None, None].expand(-1, 1, params.means.shape[-1])
        )[:, 0]
    assert batch["action"].shape == best.shape  # the current frame's label, no window
    error = (best - batch["action"]).abs().mean()
    assert error < 0.03, f"mean action error {error:.3f} after overfitting"
    assert loss.item() < -15  # sharp, confident mixture on the training actions


@pytest.mark.parametrize("kind", POLICY_TYPES)
def test_lerobot_train_runs_every_policy_type(kind, camera_dataset, tmp_path):
    """Exactly the documented command, in a subprocess, with plugin discovery."""
    out = tmp_path / "train"
    command = [
        sys.executable,
        "-m",
        "lerobot.scripts.lerobot_train",
        "--policy.discover_packages_path=optimus_policy",
        f"--policy.type={kind}",
        "--policy.preset=30M",
        "--policy.device=cpu",
        "--policy.push_to_hub=false",
        "--dataset.repo_id=test/synthetic",
        f"--dataset.root={camera_dataset}",
        f"--output_dir={out}",
        "--steps=2",
        "--batch_size=2",
        "--num_workers=0",
        "--save_freq=2",
        "--wandb.enable=false",
    ]
    if kind == "optimus_bet":
        command.append("--policy.num_bins=4")  # a 24-frame dataset has too few actions for 24
    # One OpenMP thread: with the other xdist worker's run beside it, two threads each on
    # two cores kept one CI run's 2-step trainings in oneDNN's convolution backward for
    # over 7 CPU-minutes each (the four take about a minute on one thread).
    env = os.environ | {"HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    checkpoint = out / "checkpoints" / "last" / "pretrained_model"
    assert (checkpoint / "model.safetensors").is_file()
    config = json.loads((checkpoint / "config.json").read_text())
    assert config["type"] == kind
    train_config = json.loads((checkpoint / "train_config.json").read_text())
    assert train_config["scheduler"]["type"] == "optimus_linear_decay"
    assert train_config["optimizer"]["betas"] == [0.9, 0.99]
    assert not list(checkpoint.glob("*.pkl")) and not list(checkpoint.glob("*.pt"))


def test_an_interrupted_run_resumes_from_its_last_checkpoint(state_dataset, tmp_path):
    """``--resume`` continues LeRobot's checkpoint (optimizer and step); the second run goes
    through the umbrella ``optimus train``, which must pass the flags after ``--`` on."""
    from optimus_cli.main import main as optimus_main
    from optimus_policy.cli.train import main as train_main

    out = tmp_path / "run"
    common = ["--dataset", str(state_dataset), "--repo-id", "test/synthetic", "--out", str(out)]
    first = [*common, "--preset", "lowdim", "--steps", "2", "--num-workers", "0", "--device", "cpu"]
    # bf16 autocast on the CPU too (LeRobot's Accelerator takes it from policy.dtype)
    assert train_main([*first, "--lr", "3e-4", "--dtype", "bfloat16"]) == 0
    assert checkpoint_step(last_checkpoint(out)) == 2
    saved = json.loads((last_checkpoint(out) / "train_config.json").read_text())
    assert saved["policy"]["dtype"] == "bfloat16"
    assert saved["optimizer"]["type"] == "optimus_adamw" and saved["optimizer"]["fused"]
    assert saved["optimizer"]["lr"] == pytest.approx(3e-4)
    assert saved["policy"]["optimizer_final_lr"] == pytest.approx(3e-5)
    assert optimus_main(["train", *common, "--resume", "--", "--steps=4", "--save_freq=4"]) == 0
    assert checkpoint_step(last_checkpoint(out)) == 4
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == ["000002", "000004", "last"]


def test_a_finished_run_continues_into_a_new_directory_as_one_longer_run(state_dataset, tmp_path):
    """``--continue-from`` trains a 2-step run on to 4 steps in a new directory: the short
    run is left as it was, and the weights equal those of a run that trained 4 steps.

    Dropout is off because LeRobot's resume is exact only without it: the resumed run builds
    a new DataLoader iterator after restoring the RNG, and the iterator draws its base seed
    from torch's global generator, which shifts the dropout masks (a probe found the same
    3e-4 drift for ``--resume`` in place, and none between the two resumes)."""
    from safetensors.torch import load_file

    def config(out, **fields):
        common = {"dataset": state_dataset, "repo_id": "test/synthetic", "out": out}
        run = {"preset": "lowdim", "num_workers": 0, "device": "cpu", "save_freq": 2}
        return TrainConfig(**common, **run, policy_options={"dropout": 0.0}, **fields)

    short, longer, straight = tmp_path / "short", tmp_path / "longer", tmp_path / "straight"
    first = train(config(short, steps=2))
    assert isinstance(first, TrainResult) and (first.out, first.step) == (short, 2)
    assert first.checkpoint == last_checkpoint(short)
    assert "--policy.dropout=0.0" in first.command and "--dataset.episodes=[0,1,2]" in first.command
    continued = train(TrainConfig(out=longer, continue_from=short, steps=4))
    assert continued.step == 4 and "--resume=true" in continued.command
    assert train(config(straight, steps=4)).step == 4

    assert sorted(p.name for p in (short / "checkpoints").iterdir()) == ["000002", "last"]
    assert checkpoint_step(last_checkpoint(longer)) == 4
    saved = json.loads((last_checkpoint(longer) / "train_config.json").read_text())
    assert saved["steps"] == 4 and saved["output_dir"] == str(longer.resolve())
    origin = json.loads((longer / "continued_from.json").read_text())
    assert origin == {"run": str(short.resolve()), "step": 2}
    continued = load_file(last_checkpoint(longer) / "model.safetensors")
    reference = load_file(last_checkpoint(straight) / "model.safetensors")
    first = load_file(last_checkpoint(short) / "model.safetensors")
    assert continued.keys() == reference.keys()
    assert not all(torch.equal(continued[k], first[k]) for k in continued)
    for name, tensor in reference.items():
        assert torch.equal(continued[name], tensor), name

    with pytest.raises(FileExistsError, match="not empty"):
        continue_run(short, longer, 6)
    with pytest.raises(ValueError, match="already at step 2"):
        continue_run(short, tmp_path / "new", 2)
    with pytest.raises(FileNotFoundError, match="no checkpoints"):
        continue_run(tmp_path / "new", tmp_path / "newer", 6)


def test_only_optimus_train_takes_lerobot_flags():
    from optimus_cli.main import main as optimus_main

    with pytest.raises(SystemExit):
        optimus_main(["eval", "--dataset", "d", "--expert", "--", "--steps=4"])


@pytest.mark.parametrize("lr", ["0", "-1e-4", "nan", "inf"])
def test_a_learning_rate_must_be_positive(lr):
    from optimus_policy.cli.train import build_parser

    with pytest.raises(SystemExit):
        build_parser().parse_args(["--dataset", "d", "--out", "o", "--lr", lr])


def test_dtype_auto_resolves_to_the_fast_precision_of_the_device(state_dataset, tmp_path):
    from optimus_policy.train import fast_autocast_dtype, lerobot_train_command

    def dtype_flag(device: str) -> list[str]:
        config = TrainConfig(
            out=tmp_path / "run", dataset=state_dataset, device=device, dtype="auto"
        )
        return [flag for flag in lerobot_train_command(config) if "policy.dtype" in flag]

    assert dtype_flag("cuda") == ["--policy.dtype=bfloat16"]
    assert dtype_flag("cpu") == [f"--policy.dtype={fast_autocast_dtype('cpu')}"]
    assert fast_autocast_dtype("cpu") in ("bfloat16", "float32")
    # This workspace has no torchcodec (pyproject overrides it away): PyAV, said up front.
    config = TrainConfig(out=tmp_path / "run", dataset=state_dataset)
    assert "--dataset.video_backend=pyav" in lerobot_train_command(config)


def test_the_cli_builds_the_config_the_library_takes(state_dataset, tmp_path):
    """optimus-train's flags, and those after --, map onto TrainConfig's fields."""
    from optimus_policy.cli.train import build_parser, config_from_args

    argv = ["--dataset", str(state_dataset), "--out", str(tmp_path / "run"), "--preset", "lowdim"]
    args = build_parser().parse_args([*argv, "--lr", "3e-4", "--policy", "optimus_bc_mlp"])
    config = config_from_args(args, ["--policy.ema_decay=0.9"])
    assert (config.preset, config.lr, config.policy_type) == ("lowdim", 3e-4, "optimus_bc_mlp")
    assert config.lerobot_flags == ("--policy.ema_decay=0.9",)
    assert config == TrainConfig(
        out=tmp_path / "run",
        dataset=state_dataset,
        preset="lowdim",
        lr=3e-4,
        policy_type="optimus_bc_mlp",
        lerobot_flags=("--policy.ema_decay=0.9",),
    )


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"steps": 0}, "steps must be at least 1"),
        ({"lr": float("nan")}, "lr must be a positive finite number"),
        ({"policy_type": "optimus_gpt"}, "Unknown policy type 'optimus_gpt'; choose one of"),
        ({"preset": "1B"}, "Unknown preset '1B'"),
        ({"dtype": "float16"}, "dtype must be one of"),
        ({"save_freq": 0}, "save_freq must be at least 1"),
        ({"resume": True, "continue_from": "elsewhere"}, "resume and continue_from are exclusive"),
        ({"dataset": None}, r"A new run needs a dataset \(--dataset\)"),
    ],
)
def test_a_train_config_that_cannot_work_is_refused_naming_the_fix(fields, match, tmp_path):
    with pytest.raises(ConfigError, match=match):
        TrainConfig(**({"out": tmp_path / "run", "dataset": tmp_path / "data"} | fields))


def test_a_failed_lerobot_train_raises_with_its_exit_status(state_dataset, tmp_path):
    config = TrainConfig(
        out=tmp_path / "run",
        dataset=state_dataset,
        repo_id="test/synthetic",
        preset="lowdim",
        steps=1,
        num_workers=0,
        device="cpu",
        policy_options={"context_length": 0},  # refused by the policy config, in lerobot-train
    )
    with pytest.raises(TrainingError, match="lerobot-train exited with status") as failed:
        train(config)
    assert failed.value.returncode != 0


def test_training_decodes_video_with_pyav_where_torchcodec_cannot_load(monkeypatch):
    """Without a system FFmpeg torchcodec fails to load; LeRobot would log its whole
    traceback before falling back, so the command names the decoder up front."""
    import importlib
    import importlib.machinery

    from optimus_policy import train as training

    real_find_spec, real_import = importlib.util.find_spec, importlib.import_module

    def installed(name, *args, **kwargs):
        if name == "torchcodec":
            return importlib.machinery.ModuleSpec("torchcodec", None)
        return real_find_spec(name, *args, **kwargs)

    def broken(name, *args, **kwargs):
        if name == "torchcodec":
            raise OSError("libavutil.so.59: cannot open shared object file")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(importlib.util, "find_spec", installed)
    monkeypatch.setattr(importlib, "import_module", broken)
    assert training.video_backend() == "pyav"
    monkeypatch.setattr(importlib, "import_module", lambda name, *a, **k: object())
    assert training.video_backend() == "torchcodec"
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a, **k: None)
    assert training.video_backend() == "pyav"
