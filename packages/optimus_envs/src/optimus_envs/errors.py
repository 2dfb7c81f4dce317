"""The root of every exception ``optimus_envs`` raises on purpose.

Catch :class:`OptimusEnvError` to tell our errors apart from MuJoCo's, Gymnasium's or
NumPy's. Each subclass also derives from the builtin a caller would expect (``ValueError``
for bad input, ``FileNotFoundError`` for a missing asset), so ``except ValueError`` keeps
working, and every message names the problem and the fix.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager


class OptimusEnvError(Exception):
    """An error raised by ``optimus_envs`` itself."""


class InvalidInputError(OptimusEnvError, ValueError):
    """An argument, action, reset option or simulator state that the env cannot accept."""


class NotAnOptimusEnvError(OptimusEnvError, TypeError):
    """An env that is not an Optimus env was given where one is needed (a planner's)."""


class UnknownNameError(OptimusEnvError, KeyError):
    """A name (object, surface, object set, catalog entry) that the scene or library lacks.

    ``str()`` gives the message itself, not ``KeyError``'s quoted repr of it.
    """

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class SceneSamplingError(OptimusEnvError, RuntimeError):
    """A task could not draw a valid initial scene (its regions are too small)."""


class AssetBuildError(OptimusEnvError, RuntimeError):
    """An object could not be made usable (for example, no grasp held in simulation)."""


class MissingFileError(OptimusEnvError, FileNotFoundError):
    """A file the envs were pointed to (a mesh, a grasp file, a dataset directory) is absent."""


@contextmanager
def exit_on_user_error(program: str, *user_errors: type[BaseException]) -> Iterator[None]:
    """Turn a user's mistake into one line on stderr and exit status 2, as argparse does.

    ``user_errors`` are the exception types that mean a bad command line or a conflicting
    output directory: their messages already name the problem and the fix, so a
    traceback would only bury them. Anything else is a bug and keeps its traceback, as
    do these with ``OPTIMUS_TRACEBACK=1`` set.
    """
    try:
        yield
    except user_errors as error:
        if os.environ.get("OPTIMUS_TRACEBACK") == "1":
            raise
        print(f"{program}: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
