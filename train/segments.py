"""The segments of a training run (its first start and every ``--resume``), so ``run.json`` totals all.

Each segment appends ``{"from_steps", "to_steps", "wall_seconds", "cpu_seconds"}`` to
``segments.json`` in the run directory when it ends (finished or interrupted). ``run.json``'s
``wall_seconds`` and ``cpu_seconds`` (the training budget: the process's CPU time, one torch thread)
are their sums and ``steps_per_second`` the steps trained over the wall time, not the last segment's.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from train.artefacts import write_json_atomic

__all__ = ["SEGMENTS_FILE", "add_segment", "totals"]

SEGMENTS_FILE = "segments.json"


def _read(out: Path) -> list[dict[str, Any]]:
    path = out / SEGMENTS_FILE
    return list(json.loads(path.read_text())) if path.is_file() else []


def add_segment(out: Path, from_steps: int, to_steps: int, wall_seconds: float, cpu_seconds: float) -> None:
    """Record one segment of training (env steps ``from_steps`` to ``to_steps``, its wall and CPU seconds)."""
    entry = {
        "from_steps": int(from_steps),
        "to_steps": int(to_steps),
        "wall_seconds": round(float(wall_seconds), 2),
        "cpu_seconds": round(float(cpu_seconds), 2),
    }
    write_json_atomic(out / SEGMENTS_FILE, [*_read(out), entry])


def totals(out: Path) -> tuple[float, float, int]:
    """Wall and CPU seconds of every segment and the env steps they trained (a rolled-back segment counts 0)."""
    segments = _read(out)
    wall = sum(float(s["wall_seconds"]) for s in segments)
    cpu = sum(float(s.get("cpu_seconds", 0.0)) for s in segments)
    steps = sum(max(0, int(s["to_steps"]) - int(s["from_steps"])) for s in segments)
    return wall, cpu, steps
