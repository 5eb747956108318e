r"""The rare-event rule: every scenario has enough seeds to pin down the normaliser's cost.

A scenario whose cost is set by rare events (a fall charged for the rest of the episode, a
Poisson number of pushes) has per-episode costs that spread widely, so a few seeds make a
lottery of every MRAC-relative score. The rule: the 95 % interval of the normaliser's (MRAC's)
scenario cost, the geometric mean over conditions of its mean ``J_c``, resampled as the board
resamples seeds (:mod:`eval.scoring`), lies within ±:data:`PRECISION` of its value,

.. math::

    h = \max\left(\frac{\bar J^{hi}}{\bar J} - 1,\ 1 - \frac{\bar J^{lo}}{\bar J}\right) \le 0.10 .

It is checked on the published seeds and, where the board ran them, on the fresh seeds
(:mod:`eval.fresh`): a count that holds the rule only by the luck of the published draw (no fall
among them where the normaliser falls now and then) shows as a wide fresh interval. Fresh runs
have fewer seeds, so their half-width is projected to the published count,
``h_fresh · sqrt(n_fresh / n_published)`` (intervals shrink as one over the root of the count).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from eval.scoring import ConditionCosts, score_agent

__all__ = ["PRECISION", "half_width", "rare_event_table"]

#: The bound on the normaliser's relative 95 % half-width.
PRECISION = 0.10


def half_width(name: str, costs: ConditionCosts) -> float:
    """Relative half-width ``h`` of the 95 % interval of the geometric mean over conditions of mean ``J_c``.

    >>> round(half_width("s", {"c": np.array([1.0, 1.0, 1.0])}), 6)
    0.0
    """
    ones = {c: np.ones_like(np.asarray(j, dtype=np.float64)) for c, j in costs.items()}
    point, lo, hi = score_agent({name: ones}, {name: costs}).per_scenario[name]
    return max(hi / point - 1.0, 1.0 - lo / point)


def _entry(name: str, costs: ConditionCosts, falls: float) -> dict[str, Any]:
    return {
        "episodes_per_condition": max(np.asarray(j).size for j in costs.values()),
        "episodes": sum(np.asarray(j).size for j in costs.values()),
        "fall_rate": falls,
        "half_width": half_width(name, costs),
    }


def rare_event_table(
    published: Mapping[str, tuple[ConditionCosts, float] | None],
    fresh: Mapping[str, tuple[ConditionCosts, float] | None],
) -> dict[str, Any]:
    """Per scenario: the normaliser's seeds, fall rate and half-width, published and fresh, and whether the rule holds.

    ``published`` and ``fresh`` map a scenario name to the normaliser's per-condition costs and
    its fall rate (``None`` where it did not run); ``fresh`` may be empty.
    """
    out: dict[str, Any] = {}
    for name, pub in published.items():
        if pub is None:
            continue
        entry = {"published": _entry(name, *pub)}
        holds = entry["published"]["half_width"] <= PRECISION
        got = fresh.get(name)
        if got is not None:
            f = _entry(name, *got)
            f["projected_half_width"] = f["half_width"] * math.sqrt(
                f["episodes_per_condition"] / entry["published"]["episodes_per_condition"]
            )
            entry["fresh"] = f
            holds = holds and f["projected_half_width"] <= PRECISION
        entry["holds"] = holds
        out[name] = entry
    return out
