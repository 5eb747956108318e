"""The cells of the leaderboard's Markdown tables: numbers, agents, scores with intervals, training budgets."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["agent_cell", "budget_cell", "chain", "fmt", "fresh_cell", "score_cell", "score_text", "seed_cell"]


def fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        if not math.isfinite(v):
            return "∞" if v > 0 else "—"
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.3e}"
    return str(v)


def agent_cell(row: dict[str, Any]) -> str:
    return f"{row['agent']} *(sanity)*" if row.get("sanity") else str(row["agent"])


def chain(pairs: list[dict[str, Any]]) -> str:
    """``a ≻ b ≈ c``: ≻ where the paired interval of the score ratio excludes 1, ≈ where it does not."""
    if not pairs:
        return "—"
    text = str(pairs[0]["better"])
    for p in pairs:
        text += (" ≻ " if p["resolved"] else " ≈ ") + str(p["worse"])
    return text


def score_text(entry: dict[str, Any]) -> str:
    return "n/a" if entry.get("score") is None else f"{entry['score']:.3f}"


def score_cell(entry: dict[str, Any]) -> str:
    if entry.get("score") is None:
        return "n/a"
    lo, hi = entry["score_ci"]
    return f"{entry['score']:.3f} [{lo:.2f}, {hi:.2f}]"


def fresh_cell(row: dict[str, Any], scenario: str | None = None) -> str:
    fresh = row.get("fresh")
    if fresh is None:
        return "—"
    entry = fresh if scenario is None else fresh["scenarios"].get(scenario)
    return "n/a" if entry is None else score_cell(entry)


def seed_cell(row: dict[str, Any]) -> str:
    spread = row.get("seeds")
    if spread is None:
        return "—"
    lo, hi = spread["iqm_ci"]
    low, high = spread["range"]
    return f"{spread['n_seeds']} seeds: {low:.3f}–{high:.3f}; IQM {spread['iqm']:.3f} [{lo:.2f}, {hi:.2f}]"


def budget_cell(budget: dict[str, float] | None) -> str:
    """``"1.0e6 steps, 12.5 CPU-min"`` of a learned row's ``training`` (``"—"`` for an untrained agent).

    >>> budget_cell({"env_steps": 1e6, "cpu_minutes": 12.54, "steps_per_second": 1329.0})
    '1.0e6 steps, 12.5 CPU-min'
    """
    if not budget:
        return "—"
    text = f"{budget['env_steps']:.1e} steps".replace("e+0", "e")
    return text + (f", {budget['cpu_minutes']:.1f} CPU-min" if "cpu_minutes" in budget else "")
