"""MkDocs hooks for the Optimus site (``mkdocs.yml``: ``hooks``).

- Every class and function a package exports (its ``__all__``) must have a docstring:
  the API reference documents exactly those names, and mkdocstrings skips an
  undocumented one silently, so here it is a warning, which ``mkdocs build --strict``
  (CI) turns into a failure. Attributes have no runtime docstring and are exempt; they
  are shown where a string literal follows them.
- The packages' docstrings use Sphinx roles (``:class:`TampExpert```), which Markdown
  renders as the role's name before the code span; the name is dropped.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import griffe

log = logging.getLogger("mkdocs.hooks.optimus")  # under "mkdocs": strict counts it

PACKAGES = ("optimus_envs", "optimus_tamp", "optimus_policy")
ROLE = re.compile(r":(?:py:)?(?:class|mod|func|meth|attr|data|obj|exc|const):(?=<code>)")


def on_pre_build(config) -> None:
    # The handler's paths are relative to mkdocs.yml, as mkdocstrings reads them.
    root = Path(config.config_file_path).parent
    paths = config["plugins"]["mkdocstrings"].config["handlers"]["python"]["paths"]
    paths = [str(root / path) for path in paths]
    for package in PACKAGES:
        module = griffe.load(package, search_paths=paths, resolve_aliases=False)
        for name in map(str, module.exports or ()):
            member = module[name]
            target = member.final_target if member.is_alias else member
            if (target.is_class or target.is_function) and not target.docstring:
                log.warning(f"{package}.{name} is in __all__ but has no docstring")


def on_page_content(html: str, page, config, files) -> str:
    return ROLE.sub("", html)
