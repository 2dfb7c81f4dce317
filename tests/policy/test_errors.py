"""One exception root for optimus_policy, whose classes keep their builtin bases."""

import inspect

import pytest

from optimus_policy import errors
from optimus_policy.common import cpu_features
from optimus_policy.errors import OptimusPolicyError


def _classes():
    return [
        value
        for value in vars(errors).values()
        if inspect.isclass(value) and issubclass(value, BaseException)
    ]


def test_every_exception_of_the_package_derives_from_the_root_and_a_builtin():
    for cls in _classes():
        assert issubclass(cls, OptimusPolicyError), cls
        if cls is not OptimusPolicyError:
            builtins = [b for b in cls.__mro__ if b.__module__ == "builtins"]
            # The builtin it derived from before the root existed, then Exception's chain.
            assert builtins[0] not in (Exception, BaseException, object), cls


def test_the_cpu_feature_error_is_the_root_s():
    error = cpu_features.UnsupportedCPUFeatureError
    assert error is errors.UnsupportedCPUFeatureError
    assert issubclass(error, OptimusPolicyError) and issubclass(error, RuntimeError)


def test_a_bad_policy_setting_is_caught_as_ours_and_as_a_value_error():
    from optimus_policy.transformer_gmm.configuration_transformer_gmm import (
        OptimusTransformerGMMConfig,
    )

    with pytest.raises(OptimusPolicyError, match="Unknown preset 'tiny'; choose one of"):
        OptimusTransformerGMMConfig(preset="tiny")
    with pytest.raises(ValueError, match="ema_decay must be in"):
        OptimusTransformerGMMConfig(preset="lowdim", ema_decay=1.0)


def test_a_missing_dataset_is_caught_as_ours_and_as_file_not_found(tmp_path):
    from optimus_policy.splits import episode_splits

    with pytest.raises(errors.DatasetNotFoundError, match="not a LeRobot v3 dataset"):
        episode_splits(tmp_path)
    with pytest.raises(FileNotFoundError):
        episode_splits(tmp_path)


def test_a_training_error_carries_the_exit_status():
    error = errors.TrainingError("lerobot-train exited with status 3", returncode=3)
    assert error.returncode == 3 and isinstance(error, RuntimeError)


def test_the_package_raises_no_bare_builtin_exceptions():
    """Every ``raise`` of a builtin error goes through a class of the root instead, so that
    ``except OptimusPolicyError`` catches all of ours; only the commands exit."""
    import ast
    import builtins
    from pathlib import Path

    import optimus_policy

    root = Path(optimus_policy.__file__).parent
    offenders = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.Raise) or node.exc is None:
                continue
            call = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            name = call.id if isinstance(call, ast.Name) else None
            builtin = getattr(builtins, name or "", None)
            if not (inspect.isclass(builtin) and issubclass(builtin, BaseException)):
                continue
            if name == "SystemExit" and (path.parent.name == "cli" or path.name == "errors.py"):
                continue  # the commands, and the exit they share (errors.exit_with_error)
            offenders.append(f"{path.relative_to(root)}:{node.lineno} raises {name}")
    assert offenders == []
