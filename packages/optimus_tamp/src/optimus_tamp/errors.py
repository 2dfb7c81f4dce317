"""The root of every exception ``optimus_tamp`` raises on purpose.

Catch :class:`OptimusTampError` to tell the planner's and data generator's errors apart
from those of MuJoCo, OMPL, LeRobot or NumPy. Each subclass also derives from the builtin a
caller would expect, so ``except ValueError`` keeps working; every message names the
problem and the fix.
"""

from __future__ import annotations


class OptimusTampError(Exception):
    """An error raised by ``optimus_tamp`` itself."""


class InvalidInputError(OptimusTampError, ValueError):
    """A setting, argument or file content that the planner or generator cannot accept."""


class ExpertFailure(OptimusTampError, RuntimeError):
    """The expert has no plan to follow (planning failed or replans ran out)."""


class ReplayMismatch(OptimusTampError, RuntimeError):
    """A replay did not reproduce the recorded episode (the env is not deterministic)."""


class TimingError(OptimusTampError, RuntimeError):
    """A path could not be time-parameterised within the robot's limits."""


class DemoShortfallError(OptimusTampError, RuntimeError):
    """Data generation ran out of episodes before enough demos passed the filters."""


class DatasetConflictError(OptimusTampError, FileExistsError):
    """The output directory holds a dataset that this run must not overwrite."""


class DatasetNotFoundError(OptimusTampError, FileNotFoundError):
    """A path that should hold an Optimus LeRobot dataset does not."""
