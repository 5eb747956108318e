"""The board's headline comparison: the best learned row against the best classical row.

On every key (``"overall"`` and each scenario) the best ``learned`` row and the best ``classical``
row by their score on that key are compared with the board's paired bootstrap
(:func:`eval.scoring.compare`): the ratio ``score(learned) / score(classical)`` with its 95 %
interval, resolved when the interval excludes 1. The two may be different agents on different
keys. ``hybrid`` and ``sanity`` rows take no part.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from eval.scoring import ScoreResult, compare

__all__ = ["learned_vs_classical"]


def _best(rows: Sequence[Mapping[str, Any]], kind: str, key: str) -> str | None:
    def score(r: Mapping[str, Any]) -> float | None:
        value = r["score"] if key == "overall" else r["scenarios"][key]["score"]
        return None if value is None else float(value)

    ranked = [(s, str(r["agent"])) for r in rows if r["kind"] == kind and (s := score(r)) is not None]
    return max(ranked)[1] if ranked else None


def learned_vs_classical(
    rows: Sequence[Mapping[str, Any]], scores: Mapping[str, ScoreResult], keys: Sequence[str]
) -> dict[str, Any]:
    """``{key: {"learned", "classical", "ratio", "ratio_ci", "resolved"}}`` for every key with both kinds.

    ``rows`` are the board's rows (``agent``, ``kind``, ``score``, ``scenarios``), ``scores`` their
    :class:`eval.scoring.ScoreResult` by agent name, ``keys`` ``"overall"`` and the scenario names.
    """
    out: dict[str, Any] = {}
    for key in keys:
        learned, classical = _best(rows, "learned", key), _best(rows, "classical", key)
        if learned is None or classical is None:
            continue
        c = compare(scores[learned], scores[classical], key)
        if c is None:
            continue
        out[key] = {
            "learned": learned,
            "classical": classical,
            "ratio": c[0],
            "ratio_ci": [c[1], c[2]],
            "resolved": c[1] > 1.0 or c[2] < 1.0,
        }
    return out
