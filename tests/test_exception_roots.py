"""Each package's errors share one root, and still derive from the builtin callers expect."""

from __future__ import annotations

import numpy as np
import pytest

import optimus_envs
import optimus_tamp
from optimus_tamp.datagen.config import DatagenConfig


def test_bad_input_to_an_env_is_an_optimus_env_error_and_a_value_error(reset_stack_env):
    action = np.full(reset_stack_env.action_space.shape, np.nan, np.float32)
    with pytest.raises(optimus_envs.OptimusEnvError, match="NaN") as raised:
        reset_stack_env.step(action)
    assert isinstance(raised.value, ValueError)
    with pytest.raises(optimus_envs.OptimusEnvError, match="sim_state has shape"):
        reset_stack_env.reset(options={"sim_state": np.zeros(3)})


def test_an_unknown_id_names_the_valid_ones():
    with pytest.raises(optimus_envs.UnknownEnvIdError, match="Optimus/Stack-v0") as raised:
        optimus_envs.make("Optimus/Nope-v0")
    assert isinstance(raised.value, optimus_envs.OptimusEnvError)


def test_an_unknown_name_reads_as_its_message_not_a_quoted_key():
    world = optimus_envs.make("Optimus/Stack-v0", obs_type="state")
    try:
        world.reset(seed=0)
        with pytest.raises(optimus_envs.UnknownNameError) as raised:
            world.unwrapped.oracle().object("nope")
    finally:
        world.close()
    assert isinstance(raised.value, KeyError)
    assert str(raised.value).startswith("No movable object 'nope'")


def test_bad_datagen_settings_are_an_optimus_tamp_error(tmp_path):
    with pytest.raises(optimus_tamp.OptimusTampError) as raised:
        DatagenConfig(env_id="Optimus/Stack-v0", num_demos=0, out=tmp_path / "x")
    assert isinstance(raised.value, ValueError)


def test_the_expert_failure_is_an_optimus_tamp_error():
    assert issubclass(optimus_tamp.ExpertFailure, optimus_tamp.OptimusTampError)
    assert issubclass(optimus_tamp.ExpertFailure, RuntimeError)


def test_a_cli_user_error_is_one_line_and_exit_2(tmp_path, user_error):
    from optimus_cli.main import main

    missing = tmp_path / "no-dataset"
    with user_error(r"^optimus-eval: error: No dataset at .*no-dataset; pass the directory"):
        main(["eval", "--policy", str(tmp_path / "no-run"), "--dataset", str(missing)])
