"""The spread over training seeds of a multi-seed zoo recipe, scored on the board beside its shipped seed.

A zoo entry trained with several seeds ships one of them (the median by validation score, never
by benchmark score) and carries the others as ``seed_variants`` (``{label: agent}``) with its own
label in ``seed_label``. The board runs every variant on the same scenarios and seeds as the
shipped agent, scores each against the same MRAC episodes, and reports

- every seed's overall score with its 95 % interval (the board's paired bootstrap), and
- the interquartile mean (IQM) of the ``(seed, scenario)`` score matrix with a 95 % stratified
  bootstrap interval (seeds resampled with replacement within each scenario), as Agarwal et al.,
  "Deep reinforcement learning at the edge of the statistical precipice" (NeurIPS 2021), recommend
  for few-seed comparisons. With three seeds the interval is wide; it says how far one seed's
  luck can move the score, which a single shipped row cannot.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.stats import trim_mean

from eval.scoring import ScoreResult

__all__ = ["N_SEED_BOOTSTRAP", "iqm", "seed_spread", "seed_variants"]

N_SEED_BOOTSTRAP = 2000
_SEED_BOOTSTRAP_SEED = 20211206  # the bootstrap's own generator; no agent or scenario draws from it


def seed_variants(agent: Any) -> dict[str, Any]:
    """``{label: agent}`` of the other training seeds an agent carries (empty for a single-seed agent)."""
    variants = getattr(agent, "seed_variants", None) or {}
    if not isinstance(variants, Mapping):
        raise TypeError(f"seed_variants must map a seed label to an agent, got {type(variants).__name__}")
    return dict(variants)


def iqm(scores: NDArray[np.float64]) -> float:
    """Interquartile mean: the mean of the middle 50 % of ``scores`` (scipy's 25 % trimmed mean)."""
    return float(trim_mean(np.ravel(scores), 0.25))


def seed_spread(
    shipped_label: str,
    shipped: ScoreResult,
    others: Mapping[str, ScoreResult],
    n_boot: int = N_SEED_BOOTSTRAP,
) -> dict[str, Any] | None:
    """Per-seed overall scores, and the IQM over ``(seed, scenario)`` scores with its stratified interval.

    Only the scenarios that every seed was scored on enter the IQM; ``None`` if there is none or
    the shipped seed has no overall score.

    Examples
    --------
    >>> a = ScoreResult({"s": (2.0, 1.9, 2.1)}, {}, (2.0, 1.9, 2.1), ("s",), {})
    >>> b = ScoreResult({"s": (1.0, 0.9, 1.1)}, {}, (1.0, 0.9, 1.1), ("s",), {})
    >>> doc = seed_spread("seed 0", a, {"seed 1": b})
    >>> doc["n_seeds"], doc["iqm"], doc["range"]
    (2, 1.5, [1.0, 2.0])
    """
    results = {shipped_label: shipped, **others}
    if shipped.overall is None:
        return None
    common = [s for s in shipped.per_scenario if all(s in r.per_scenario for r in results.values())]
    if not common:
        return None
    matrix = np.array([[r.per_scenario[s][0] for s in common] for r in results.values()])  # (seeds, scenarios)
    rng = np.random.default_rng(_SEED_BOOTSTRAP_SEED)
    n_seeds = len(results)
    idx = rng.integers(n_seeds, size=(n_boot, n_seeds, len(common)))  # per scenario, seeds drawn with replacement
    boot = matrix[idx, np.arange(len(common))]  # (n_boot, n_seeds, scenarios)
    boot_iqm = trim_mean(boot.reshape(n_boot, -1), 0.25, axis=1)
    lo, hi = np.percentile(boot_iqm, [2.5, 97.5])
    overall = [r.overall[0] for r in results.values() if r.overall is not None]
    return {
        "shipped": shipped_label,
        "n_seeds": n_seeds,
        "scenarios": common,
        "seeds": {
            label: {
                "score": r.overall[0] if r.overall else None,
                "score_ci": [r.overall[1], r.overall[2]] if r.overall else None,
            }
            for label, r in results.items()
        },
        "iqm": iqm(matrix),
        "iqm_ci": [float(lo), float(hi)],
        "range": [float(min(overall)), float(max(overall))],
    }
