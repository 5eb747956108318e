"""rl-zoo3 compatibility: ``python -m rl_zoo3.train --algo ppo --env Segway-v0 --gym-packages segway_env``.

Runs only where rl-zoo3 is installed (it is not a dependency: ``pip install rl_zoo3``).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest


def test_rl_zoo3_trains_segway(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3")
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "Segway-v0",
           "--gym-packages", "segway_env", "-n", "512", "--log-folder", str(tmp_path), "-tb", ""]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert list(tmp_path.rglob("Segway-v0.zip")), done.stdout[-2000:]
