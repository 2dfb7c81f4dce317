"""Locate the Franka Panda description shipped by the PyPI package ``example-robot-data``.

That package has no importable Python module: it installs a cmeel prefix into site-packages,
so the files are found through ``sysconfig`` rather than ``importlib.resources``.
"""

from __future__ import annotations

import sysconfig
from dataclasses import dataclass
from pathlib import Path

from optimus_envs.errors import OptimusEnvError

_RELATIVE_DIR = Path("cmeel.prefix/share/example-robot-data/robots/panda_description")
_PACKAGE_URI = "package://example-robot-data/robots/panda_description/"


class MissingAssetError(OptimusEnvError, FileNotFoundError):
    """A robot asset the environments need is not installed."""


@dataclass(frozen=True)
class PandaFiles:
    """Absolute paths of the Panda URDF and its mesh folders."""

    root: Path

    @property
    def urdf(self) -> Path:
        return self.root / "urdf" / "panda.urdf"

    @property
    def srdf(self) -> Path:
        return self.root / "srdf" / "panda.srdf"

    @property
    def collision_mesh_dir(self) -> Path:
        return self.root / "meshes" / "collision"

    @property
    def visual_mesh_dir(self) -> Path:
        return self.root / "meshes" / "visual"

    def urdf_text_with_absolute_paths(self) -> str:
        """The URDF with ``package://`` URIs rewritten to absolute paths.

        MuJoCo's URDF importer does not resolve ROS package URIs.
        """
        return self.urdf.read_text().replace(_PACKAGE_URI, f"{self.root}/")


def _candidate_roots() -> list[Path]:
    scheme_paths = sysconfig.get_paths()
    seen: list[Path] = []
    for key in ("purelib", "platlib", "data"):
        candidate = Path(scheme_paths[key]) / _RELATIVE_DIR
        if candidate not in seen:
            seen.append(candidate)
    return seen


def find_panda_files(search_roots: list[Path] | None = None) -> PandaFiles:
    """Return the installed Panda description, or fail with what to install.

    ``search_roots`` overrides the site-packages locations (for tests and custom installs).
    """
    roots = _candidate_roots() if search_roots is None else search_roots
    for root in roots:
        files = PandaFiles(root)
        if files.urdf.is_file():
            missing = [
                p
                for p in (files.srdf, files.collision_mesh_dir, files.visual_mesh_dir)
                if not p.exists()
            ]
            if missing:
                raise MissingAssetError(
                    f"The Panda description at {root} is incomplete (missing {missing}). "
                    "Reinstall it: pip install --force-reinstall 'example-robot-data>=6,<7'."
                )
            return files
    searched = ", ".join(str(p) for p in roots)
    raise MissingAssetError(
        f"Franka Panda URDF not found (searched {searched}). "
        "Install the robot description: pip install 'example-robot-data>=6,<7'."
    )


def panda_urdf_path() -> Path:
    """Path of the Panda URDF, for loading the same kinematics in Pinocchio."""
    return find_panda_files().urdf
