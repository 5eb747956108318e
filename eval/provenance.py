"""Provenance of a result: the git commit and the versions of the packages it depends on.

Shared by the leaderboard's manifest and by every training run's ``run.json``.
"""

from __future__ import annotations

import importlib.metadata
import platform
import subprocess
from pathlib import Path

__all__ = ["PACKAGES", "git_state", "package_versions"]

#: The distributions whose versions every manifest records.
PACKAGES = (
    "segway-gym",
    "gymnasium",
    "numpy",
    "scipy",
    "control",
    "matplotlib",
    "stable-baselines3",
    "sb3-contrib",
    "torch",
    "pymunk",
)


def git_state(root: Path | None = None) -> dict[str, str | bool | None]:
    """``{"commit": sha, "dirty": bool}`` of the checkout at ``root`` (this project's by default); ``None``s outside git."""
    cwd = root or Path(__file__).resolve().parent.parent
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": sha, "dirty": bool(dirty)}


def package_versions() -> dict[str, str | None]:
    """Python's version and each of :data:`PACKAGES` (``None`` where not installed)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for pkg in PACKAGES:
        try:
            out[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            out[pkg] = None
    return out
