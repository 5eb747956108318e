"""``leaderboard.csv``: one row per agent and scenario (and per agent overall), from the board's document."""

from __future__ import annotations

import csv
import io
from typing import Any

from eval.metrics import METRIC_NAMES

__all__ = ["CSV_FIELDS", "board_csv"]


CSV_FIELDS = [
    "agent",
    "kind",
    "env_id",
    "scenario",
    "version",
    "status",
    "score",
    "score_ci_low",
    "score_ci_high",
    "episodes",
    "fall_rate",
    "J_mean",
    "J_std",
    "J_worst",
    "J_cvar",
    "J_ci_low",
    "J_ci_high",
    *[f"{m}_mean" for m in METRIC_NAMES if m not in ("fell", "J")],
    "fresh_score",
    "fresh_score_ci_low",
    "fresh_score_ci_high",
    "fresh_episodes",
    "fresh_fall_rate",
]


def _fresh_fields(entry: dict[str, Any] | None) -> dict[str, Any]:
    if entry is None:
        return {}
    ci = entry["score_ci"] or [None, None]
    return {
        "fresh_score": entry["score"],
        "fresh_score_ci_low": ci[0],
        "fresh_score_ci_high": ci[1],
        "fresh_episodes": entry.get("episodes"),
        "fresh_fall_rate": entry.get("fall_rate"),
    }


def board_csv(document: dict[str, Any]) -> str:
    """``leaderboard.csv``: one row per (agent, scenario) plus one ``overall`` row per agent."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, lineterminator="\n")
    w.writeheader()
    for row in document["rows"]:
        ci = row["score_ci"] or [None, None]
        fresh = row.get("fresh")
        w.writerow(
            {
                "agent": row["agent"],
                "kind": row["kind"],
                "env_id": row["env_id"],
                "scenario": "overall",
                "status": "ok" if row["score"] else "n/a",
                "score": row["score"],
                "score_ci_low": ci[0],
                "score_ci_high": ci[1],
                **_fresh_fields(fresh),
            }
        )
        for name, s in row["scenarios"].items():
            rec: dict[str, Any] = {
                "agent": row["agent"],
                "kind": row["kind"],
                "env_id": row["env_id"],
                "scenario": name,
                "status": s["status"],
            }
            if s["status"] == "ok":
                sci = s["score_ci"] or [None, None]
                rec.update(
                    version=s["version"],
                    score=s["score"],
                    score_ci_low=sci[0],
                    score_ci_high=sci[1],
                    episodes=s["episodes"],
                    fall_rate=s["fall_rate"],
                    J_mean=s["J"]["mean"],
                    J_std=s["J"]["std"],
                    J_worst=s["J"]["worst"],
                    J_cvar=s["J"]["cvar"],
                    J_ci_low=s["J"]["ci_low"],
                    J_ci_high=s["J"]["ci_high"],
                )
                for m in METRIC_NAMES:
                    if m not in ("fell", "J"):
                        rec[f"{m}_mean"] = s[m]["mean"]
                rec.update(_fresh_fields(fresh["scenarios"].get(name) if fresh else None))
            w.writerow(rec)
    return buf.getvalue()
