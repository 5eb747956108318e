"""The training budget of a learned agent, read from its ``run.json`` (what the board's budget column shows)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["training_budget"]


def training_budget(run: Mapping[str, Any]) -> dict[str, float] | None:
    """``{"env_steps", "cpu_minutes", "steps_per_second"}`` of a run (``None`` without ``timesteps``).

    ``cpu_minutes`` is the training process's CPU time (``run.json``'s ``cpu_seconds``, one torch
    thread) or, for runs recorded before it was kept, ``wall_seconds``; ``steps_per_second`` is env
    steps per CPU second. Keys whose inputs are missing are left out.
    """
    steps = run.get("timesteps")
    if not isinstance(steps, (int, float)) or isinstance(steps, bool) or steps <= 0:
        return None
    out: dict[str, float] = {"env_steps": float(steps)}
    seconds = run.get("cpu_seconds", run.get("wall_seconds"))
    if isinstance(seconds, (int, float)) and not isinstance(seconds, bool) and math.isfinite(seconds) and seconds > 0:
        out["cpu_minutes"] = round(float(seconds) / 60.0, 2)
        out["steps_per_second"] = round(float(steps) / float(seconds), 1)
    return out
