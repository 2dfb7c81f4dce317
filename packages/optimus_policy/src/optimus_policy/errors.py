"""The exceptions of ``optimus_policy``: one root, :class:`OptimusPolicyError`.

Every exception this package raises on purpose derives from it, so a caller can catch
ours apart from LeRobot's, PyTorch's or its own (``except OptimusPolicyError``). Each
class also derives from the builtin that the package raised before it had a root
(``ValueError``, ``FileNotFoundError``, ...), so code that caught those keeps working.
Every message names what is wrong and how to fix it.

This module imports nothing, so that any module of the package can raise from it.
"""

from __future__ import annotations

import os
import sys
from typing import NoReturn


class OptimusPolicyError(Exception):
    """The root of every exception that ``optimus_policy`` raises on purpose."""


class ConfigError(OptimusPolicyError, ValueError):
    """A setting that cannot work: a policy config field, a train, evaluation, selection
    or averaging config field, an acting override, or a module's build option."""


class InputError(OptimusPolicyError, ValueError):
    """A tensor or batch handed to a policy or module has the wrong shape or layout."""


class DatasetError(OptimusPolicyError, ValueError):
    """A dataset lacks what the call needs (train or validation episodes, simulator
    states, the generator's env id, enough actions)."""


class DatasetNotFoundError(OptimusPolicyError, FileNotFoundError):
    """No LeRobot v3 dataset where one was expected."""


class CheckpointError(OptimusPolicyError, ValueError):
    """A checkpoint that exists but cannot be used: damaged weights, another model's
    files, inputs the env does not provide, or a run that is already past the step."""


class CheckpointNotFoundError(OptimusPolicyError, FileNotFoundError):
    """No checkpoint (or no run with checkpoints) where one was expected."""


class OutputExistsError(OptimusPolicyError, FileExistsError):
    """An output directory that must be new or empty is not."""


class SimulatorNotInstalledError(OptimusPolicyError, ImportError):
    """Rollouts need ``optimus-envs``, the ``sim`` extra, and it is not installed."""


class UnsupportedCPUFeatureError(OptimusPolicyError, RuntimeError):
    """A precision or plan was asked for that this CPU cannot run."""


class PolicyStateError(OptimusPolicyError, RuntimeError):
    """A policy method was called in a state where it cannot run (for example an EMA
    update in eval mode)."""


class LeRobotVersionError(OptimusPolicyError, RuntimeError):
    """The installed LeRobot is not the release a backport was written for."""


class TrainingError(OptimusPolicyError, RuntimeError):
    """``lerobot-train`` exited with an error; its own log, above, says why."""

    def __init__(self, message: str, returncode: int) -> None:
        super().__init__(message)
        self.returncode = returncode


def exit_with_error(program: str, error: BaseException) -> NoReturn:
    """End a command on a user's mistake: one line on stderr and exit status 2, as argparse
    does for a bad command line.

    Our errors' messages name the problem and the fix, so a traceback would only bury
    them; ``OPTIMUS_TRACEBACK=1`` shows it anyway. Anything else is a bug and keeps its
    traceback (callers catch only the package's own errors).
    """
    if os.environ.get("OPTIMUS_TRACEBACK") == "1":
        raise error
    print(f"{program}: error: {error}", file=sys.stderr)
    raise SystemExit(2) from None
