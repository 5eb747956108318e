"""MRAC-relative scores with paired bootstrap intervals.

Score of agent ``a`` on scenario ``s``: ``S_s(a) = mean_J_s(MRAC) / mean_J_s(a)`` over the
scenario's episodes (the same seeds for both); overall score: the geometric mean of ``S_s(a)`` over
the scenarios the agent and MRAC both ran. MRAC scores exactly 1.0; higher is better.

Intervals: a paired bootstrap over episodes. For each scenario, :data:`N_BOOTSTRAP` resamples of
its episode indices are drawn from a generator seeded by :data:`BOOTSTRAP_SEED` and the scenario
name (so every agent is resampled with the *same* indices as MRAC); the score interval is the
2.5–97.5 % percentile of the resampled ratios, the overall interval that of their geometric mean.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from eval.metrics import bootstrap_indices

__all__ = ["BOOTSTRAP_SEED", "N_BOOTSTRAP", "ScoreResult", "scenario_indices", "score_agent"]

FloatArray = NDArray[np.float64]

#: Bootstrap resamples per scenario, and the seed they are drawn from.
N_BOOTSTRAP = 2000
BOOTSTRAP_SEED = 20_260_101


def scenario_indices(scenario: str, n_episodes: int, n_boot: int = N_BOOTSTRAP) -> NDArray[np.intp]:
    """The bootstrap resamples ``(n_boot, n_episodes)`` of one scenario, identical for every agent."""
    rng = np.random.default_rng([BOOTSTRAP_SEED, zlib.crc32(scenario.encode())])
    return bootstrap_indices(n_episodes, n_boot, rng)


class ScoreResult:
    """Scores of one agent: per scenario (value, interval) and overall."""

    def __init__(
        self,
        per_scenario: dict[str, tuple[float, float, float]],
        overall: tuple[float, float, float] | None,
        scored: Sequence[str],
    ) -> None:
        self.per_scenario = per_scenario
        self.overall = overall
        self.scored = tuple(scored)


def score_agent(
    agent_costs: Mapping[str, FloatArray | None],
    reference_costs: Mapping[str, FloatArray | None],
    n_boot: int = N_BOOTSTRAP,
) -> ScoreResult:
    """Per-scenario and overall scores of one agent from per-episode costs ``J``.

    Parameters
    ----------
    agent_costs, reference_costs : mapping scenario name -> array of per-episode J, or None (n/a)
        The agent's and the reference (MRAC) agent's costs, episodes in the same order.
    n_boot : int
        Bootstrap resamples.

    Returns
    -------
    ScoreResult
        ``per_scenario[name] = (score, ci_low, ci_high)`` for every scenario both ran; ``overall``
        the geometric mean with its interval, ``None`` if no scenario could be scored.

    Examples
    --------
    >>> j = {"step": np.array([1.0, 2.0, 3.0])}
    >>> r = score_agent(j, j)
    >>> r.per_scenario["step"], r.overall
    ((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))
    """
    per: dict[str, tuple[float, float, float]] = {}
    boots: list[FloatArray] = []
    scored = []
    for name, costs in agent_costs.items():
        ref = reference_costs.get(name)
        if costs is None or ref is None:
            continue
        a = np.asarray(costs, dtype=np.float64)
        b = np.asarray(ref, dtype=np.float64)
        if a.shape != b.shape:
            raise ValueError(
                f"scenario {name!r}: the agent ran {a.shape[0]} episodes, the reference {b.shape[0]}; "
                "both must run the same episodes"
            )
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and np.all(a > 0) and np.all(b > 0)):
            raise ValueError(f"scenario {name!r}: costs J must be finite and > 0 to form a ratio")
        idx = scenario_indices(name, a.size, n_boot)
        ratio = float(np.mean(b) / np.mean(a))
        boot = np.mean(b[idx], axis=1) / np.mean(a[idx], axis=1)
        lo, hi = np.percentile(boot, [2.5, 97.5])
        per[name] = (ratio, float(lo), float(hi))
        boots.append(np.log(boot))
        scored.append(name)
    if not per:
        return ScoreResult(per, None, scored)
    overall = math.exp(math.fsum(math.log(v[0]) for v in per.values()) / len(per))
    geo = np.exp(np.mean(np.stack(boots), axis=0))
    lo, hi = np.percentile(geo, [2.5, 97.5])
    return ScoreResult(per, (overall, float(lo), float(hi)), scored)
