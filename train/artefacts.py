"""Run artefacts: what every training run writes beside its model so any result can be re-derived."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from eval.atomic import write_text
from eval.provenance import git_state, package_versions

__all__ = ["git_commit", "package_versions", "write_json_atomic", "write_text_atomic"]


def git_commit(cwd: Path | None = None) -> str:
    """The current commit (with ``-dirty`` if tracked files have changes), or ``"unknown"`` outside git."""
    state = git_state(cwd)
    if state["commit"] is None:
        return "unknown"
    return f"{state['commit']}{'-dirty' if state['dirty'] else ''}"


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    write_text(path, text)


def write_json_atomic(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON atomically."""
    write_text_atomic(path, json.dumps(data, indent=2, sort_keys=True, default=str) + "\n")
