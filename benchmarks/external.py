"""What :mod:`benchmarks` measures in other processes (kernel compile time, the leaderboard's wall time) and the machine.

Each runs a fresh interpreter or the installed ``segway-leaderboard``, so its figure includes no
state of the measuring process; :func:`machine_info` says what a reader needs to weigh the numbers.
"""

from __future__ import annotations

import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["LeaderboardResult", "machine_info", "measure_compile", "measure_leaderboard"]


# ---------------------------------------------------------------------- compile time
def measure_compile() -> dict[str, float | None]:
    """Seconds to compile the kernel in a fresh process with an empty numba cache, then to load the cache.

    Both in subprocesses (``NUMBA_CACHE_DIR`` a temporary folder), so no other figure includes them.
    """
    code = "import time; t = time.perf_counter(); from segway_env import kernel_rows; kernel_rows.warm_up(); print(time.perf_counter() - t)"
    result: dict[str, float | None] = {}
    with tempfile.TemporaryDirectory(prefix="segway-numba-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for name in ("compile (empty cache)", "load (cached)"):
            proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False)
            result[name] = float(proc.stdout.split()[-1]) if proc.returncode == 0 and proc.stdout.split() else None
    return result


# ---------------------------------------------------------------------- leaderboard
@dataclass(frozen=True)
class LeaderboardResult:
    """Wall time of ``segway-leaderboard`` (s), or why it was not measured."""

    wall_s: float | None
    note: str
    command: tuple[str, ...] = ()


def measure_leaderboard(timeout_s: float = 150.0, extra_args: Sequence[str] = ()) -> LeaderboardResult:
    """Run the full ``segway-leaderboard`` into a temporary folder and time it.

    Looked up on ``PATH`` (then beside the running interpreter) at run time; if it does not exist, or fails, or takes longer than
    ``timeout_s`` seconds, the result says so instead of a number.
    """
    # on PATH, or beside this interpreter (``make bench`` runs .venv/bin/python without activating it)
    exe = shutil.which("segway-leaderboard") or shutil.which("segway-leaderboard", path=os.path.dirname(sys.executable))
    if exe is None:
        return LeaderboardResult(None, "n/a: segway-leaderboard is not installed")
    with tempfile.TemporaryDirectory(prefix="segway-bench-") as out:
        command = (exe, "--out", out, "--quiet", *extra_args)
        start = time.perf_counter()
        try:
            proc = subprocess.run(command, capture_output=True, text=True, timeout=timeout_s, check=False)
        except subprocess.TimeoutExpired:
            return LeaderboardResult(None, f"not finished within {timeout_s:.0f} s (stopped)", command)
        wall = time.perf_counter() - start
    shown = ("segway-leaderboard", "--out", "<tmp>", "--quiet", *extra_args)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no output"]
        return LeaderboardResult(None, f"failed (exit {proc.returncode}): {tail[0][:120]}", shown)
    reported = re.search(r"wall time ([0-9.]+) s", proc.stdout)
    note = f"its own timer: {reported.group(1)} s" if reported else "process wall time"
    return LeaderboardResult(wall, note, shown)


def machine_info() -> dict[str, Any]:
    """CPU, cores, load, Python and library versions, commit: what a reader needs to weigh the numbers."""
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions: dict[str, str] = {}
    for module in ("numpy", "gymnasium", "stable_baselines3", "torch", "control"):
        try:
            versions[module] = __import__(module).__version__
        except ImportError:
            versions[module] = "not installed"
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False, timeout=10
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "versions": versions,
        "commit": commit or "unknown",
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    }
