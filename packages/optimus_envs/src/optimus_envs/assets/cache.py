"""The per-user cache directory for converted assets."""

from __future__ import annotations

import os
from pathlib import Path

import platformdirs

CACHE_ENV_VAR = "OPTIMUS_CACHE_DIR"


def cache_root() -> Path:
    """Root of Optimus' on-disk cache; ``$OPTIMUS_CACHE_DIR`` overrides the per-user default."""
    override = os.environ.get(CACHE_ENV_VAR)
    root = Path(override) if override else Path(platformdirs.user_cache_dir("optimus"))
    root.mkdir(parents=True, exist_ok=True)
    return root
