"""The weights' exponential moving average (``ema_decay``): updated in training, acted with."""

import pytest
import torch
from safetensors.torch import load_file

from optimus_policy.common.ema import WeightEMA

from .conftest import POLICIES, lowdim_rollout_policy, make_policy, training_batch
from .synthetic import train_lowdim_run


def _train_steps(policy, steps: int, seed: int = 0) -> None:
    """Optimiser steps as ``lerobot-train`` takes them: step, then ``policy.update()``."""
    policy.train()
    optimizer = torch.optim.AdamW(policy.get_optim_params(), lr=1e-2)
    for step in range(steps):
        loss, _ = policy.forward(training_batch(policy, seed=seed + step))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        policy.update()


def _parameters(policy) -> dict[str, torch.Tensor]:
    return {n: p.detach().clone() for n, p in policy.named_parameters()}


def test_the_average_follows_the_warmed_up_decay():
    torch.manual_seed(0)
    weight = torch.nn.Parameter(torch.zeros(3))
    ema = WeightEMA([("w", weight)], decay=0.9)
    expected = torch.zeros(3)
    for step in range(30):
        with torch.no_grad():
            weight.fill_(float(step + 1))
        decay = min(0.9, (1 + step) / (10 + step))
        assert ema.current_decay() == pytest.approx(decay)
        ema.update([weight])
        expected = decay * expected + (1 - decay) * weight.detach()
        torch.testing.assert_close(ema.averages()[0], expected)
    assert float(ema.updates) == 30


@pytest.mark.parametrize("kind", sorted(POLICIES))
def test_eval_mode_acts_with_the_average_and_train_mode_trains_the_weights(kind):
    torch.manual_seed(0)
    policy = make_policy(kind, preset="lowdim", ema_decay=0.5)
    _train_steps(policy, 3)
    trained = _parameters(policy)
    averages = dict(zip(policy.ema.names, policy.ema.averages(), strict=True))
    assert any(not torch.equal(trained[n], averages[n]) for n in averages)
    averages = {n: a.clone() for n, a in averages.items()}

    policy.eval()
    for name, parameter in policy.named_parameters():
        assert torch.equal(parameter, averages.get(name, trained[name])), name
    state = policy.state_dict()  # canonical in either mode
    for name in trained:
        assert torch.equal(state[name], trained[name]), name
    for name, average in averages.items():
        assert torch.equal(state[f"ema.{name.replace('.', '__')}"], average)
    with pytest.raises(RuntimeError, match="eval mode"):
        policy.update()

    policy.train()
    for name, parameter in policy.named_parameters():
        assert torch.equal(parameter, trained[name]), name


def test_without_a_decay_nothing_is_averaged():
    policy = make_policy(preset="lowdim")
    assert policy.ema is None
    before = _parameters(policy)
    policy.update()
    policy.eval()
    assert all(torch.equal(p, before[n]) for n, p in policy.named_parameters())


def test_act_with_ema_false_keeps_the_training_weights_at_evaluation():
    torch.manual_seed(0)
    policy = make_policy(preset="lowdim", ema_decay=0.5, act_with_ema=False)
    _train_steps(policy, 2)
    trained = _parameters(policy)
    policy.eval()
    assert all(torch.equal(p, trained[n]) for n, p in policy.named_parameters())


@pytest.mark.parametrize("decay", [0.0, 1.0, -0.1, 1.5])
def test_a_decay_outside_the_open_unit_interval_is_refused(decay):
    with pytest.raises(ValueError, match="ema_decay must be in"):
        make_policy(preset="lowdim", ema_decay=decay)


def test_a_saved_policy_acts_as_the_original_and_resumes_from_its_weights(tmp_path):
    policy, frame = lowdim_rollout_policy("optimus_transformer_gmm", ema_decay=0.5)
    _train_steps(policy, 3)
    trained = _parameters(policy)
    policy.eval()  # saved in eval mode: state_dict must still be canonical
    policy.save_pretrained(tmp_path / "model")
    loaded = type(policy).from_pretrained(tmp_path / "model")  # eval mode, averages in
    for key in ("predict", "again"):
        torch.manual_seed(1)
        policy.reset()
        expected = policy.select_action(frame)
        torch.manual_seed(1)
        loaded.reset()
        torch.testing.assert_close(loaded.select_action(frame), expected, msg=key)
    loaded.train()
    for name, parameter in loaded.named_parameters():
        assert torch.equal(parameter, trained[name]), name
    assert float(loaded.ema.updates) == 3


def test_camera_policies_act_in_channels_last_and_save_and_train_contiguously(tmp_path):
    torch.manual_seed(0)
    policy = make_policy(preset="30M", ema_decay=0.5)
    _train_steps(policy, 1)
    trunk = [n for n, _ in policy.named_parameters() if ".trunk." in n and n.endswith("weight")]
    conv = next(n for n in trunk if dict(policy.named_parameters())[n].dim() == 4)
    average = dict(zip(policy.ema.names, policy.ema.averages(), strict=True))[conv].clone()
    policy.eval()
    acting = dict(policy.named_parameters())[conv]
    assert acting.is_contiguous(memory_format=torch.channels_last)
    assert torch.equal(acting, average)
    policy.save_pretrained(tmp_path / "model")  # safetensors refuses non-contiguous tensors
    saved = load_file(tmp_path / "model" / "model.safetensors")
    assert torch.equal(saved[f"ema.{conv.replace('.', '__')}"], average)
    policy.train()
    assert all(p.is_contiguous() for p in policy.parameters())
    assert all(a.is_contiguous() for a in policy.ema.averages())
    _train_steps(policy, 1, seed=1)  # the optimiser still trains the training weights


def test_lerobot_train_saves_the_average_and_evaluation_loads_it(tmp_path):
    from optimus_policy.acting import ActingOverrides
    from optimus_policy.checkpoints import load_policy

    run = train_lowdim_run(tmp_path, policy_options={"ema_decay": 0.9})
    checkpoint = run / "checkpoints" / "last" / "pretrained_model"
    state = load_file(checkpoint / "model.safetensors")
    assert float(state["ema.updates"]) == 2  # lerobot-train called update() per step
    averaged = [k for k in state if k.startswith("ema.") and k != "ema.updates"]
    assert averaged
    loaded = load_policy(checkpoint, "cpu")
    policy = loaded.policy
    config = loaded.config
    assert config.ema_decay == 0.9
    parameters = dict(policy.named_parameters())
    for key in averaged:
        name = key.removeprefix("ema.").replace("__", ".")
        assert torch.equal(parameters[name], state[key]), name

    # optimus-eval --no-ema
    loaded = load_policy(checkpoint, "cpu", ActingOverrides(no_ema=True))
    trained = loaded.policy
    config = loaded.config
    assert config.act_with_ema is False
    parameters = dict(trained.named_parameters())
    for key in averaged:
        name = key.removeprefix("ema.").replace("__", ".")
        assert torch.equal(parameters[name], state[name]), name
    assert any(
        not torch.equal(state[k], state[k.removeprefix("ema.").replace("__", ".")])
        for k in averaged
    )


def test_no_ema_is_refused_for_a_policy_trained_without_one(tmp_path):
    from optimus_policy.acting import ActingOverrides
    from optimus_policy.checkpoints import load_policy

    make_policy(preset="lowdim").save_pretrained(tmp_path / "plain")
    with pytest.raises(ValueError, match="without an EMA"):
        load_policy(tmp_path / "plain", "cpu", ActingOverrides(no_ema=True))
