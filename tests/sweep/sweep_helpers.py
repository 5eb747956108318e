"""Helpers of the sweep tests: the tiny sweep (PPO, 2 seeds x 256 steps, 2 scenarios x 1 episode) and its output."""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sweep.cli import main

#: segway-sweep arguments of the tiny sweep (the backend and --out are added per test).
TINY = [
    "--algos", "ppo",
    "--seeds", "0", "1",
    "--timesteps", "256",
    "--n-envs", "2",
    "--hyperparams", "n_steps=64", "batch_size=64", "n_epochs=1",
    "--scenarios", "step", "push",
    "--episodes", "1",
    "--baselines", "lqr",
    "--workers", "2",
]  # fmt: skip


@dataclass
class SweepRun:
    """A finished sweep: its folder, exit code, printed table and sweep.json."""

    out: Path
    code: int
    stdout: str
    document: dict[str, Any]


def run_cli(out: Path, backend: str, *extra: str) -> SweepRun:
    """Run ``segway-sweep`` (the tiny sweep) into ``out`` and capture what it prints."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main([*TINY, "--backend", backend, "--out", str(out), *extra])
    return SweepRun(out, code, buf.getvalue(), json.loads((out / "sweep.json").read_text()))


def table(stdout: str) -> list[str]:
    """The aggregate table's lines from segway-sweep's output."""
    return [line for line in stdout.splitlines() if line.startswith("|")]
