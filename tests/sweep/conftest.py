"""Fixtures of the sweep tests: the tiny sweep on the local pool, run once per session."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

sys.path.insert(0, str(Path(__file__).parent))

from sweep_helpers import SweepRun, run_cli


@pytest.fixture(scope="session")
def local_sweep(tmp_path_factory: pytest.TempPathFactory) -> SweepRun:
    """The tiny sweep on the local process pool (2 workers), run once per session."""
    return run_cli(tmp_path_factory.mktemp("sweep-local"), "local")
