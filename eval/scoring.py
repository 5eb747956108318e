"""MRAC-relative scores per condition, with paired bootstrap intervals.

A scenario is made of *conditions* (one sine frequency, one rider mass, one initial tilt, ...),
each run on the same seeded episodes by every agent. Score of agent ``a`` on scenario ``s``:

    S_s(a) = exp( mean_c log( mean J_c(MRAC) / mean J_c(a) ) )

the geometric mean over the conditions ``c`` of the per-condition cost ratios. One condition whose
cost is large for everyone (a fast sinusoid, a heavy rider) therefore weighs as much as any other,
instead of deciding the scenario as it would in one ratio of pooled means. Overall score: the
geometric mean of ``S_s(a)`` over the scenarios the agent and MRAC both ran. MRAC scores exactly
1.0; higher is better.

Intervals: a paired bootstrap with the same structure. Episode ``i`` of every condition of a
scenario has the same seed (common random numbers, :mod:`eval.scenarios`), so a resample draws
*seed positions* ``i`` with replacement, :data:`N_BOOTSTRAP` times, from a generator seeded by
:data:`BOOTSTRAP_SEED` and the scenario name, and applies them to every condition and to every
agent alike (a condition with its own number of episodes draws its own positions from a generator
that also hashes the condition). Each resample gives per-condition ratios, their geometric mean
(the scenario's resampled score) and the geometric mean over scenarios (the overall one); the
interval is the 2.5–97.5 % percentile. Because every agent is resampled with the same positions,
the ratio of two agents' scores has a paired interval too (:func:`compare`): a difference is
*resolved* when that interval excludes 1.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from eval.metrics import bootstrap_indices

__all__ = [
    "BOOTSTRAP_SEED",
    "N_BOOTSTRAP",
    "ConditionCosts",
    "ScoreResult",
    "compare",
    "condition_indices",
    "score_agent",
]

FloatArray = NDArray[np.float64]
#: Per-episode costs ``J`` of one scenario, by condition (episodes in the scenario's order).
ConditionCosts = Mapping[str, FloatArray]

#: Bootstrap resamples per scenario, and the seed they are drawn from.
N_BOOTSTRAP = 2000
BOOTSTRAP_SEED = 20_260_101


def condition_indices(
    scenario: str, condition: str | None, n_episodes: int, n_boot: int = N_BOOTSTRAP
) -> NDArray[np.intp]:
    """Resampled seed positions ``(n_boot, n_episodes)``, identical for every agent.

    ``condition=None`` gives the scenario's shared positions (used by every condition with the
    scenario's common episode count); a condition name gives positions of its own.
    """
    key = [BOOTSTRAP_SEED, zlib.crc32(scenario.encode())]
    if condition is not None:
        key.append(zlib.crc32(condition.encode()))
    return bootstrap_indices(n_episodes, n_boot, np.random.default_rng(key))


@dataclass
class ScoreResult:
    """Scores of one agent.

    Attributes
    ----------
    per_scenario : dict
        ``name -> (score, ci_low, ci_high)``.
    per_condition : dict
        ``name -> {condition: cost ratio}``.
    overall : tuple or None
        ``(score, ci_low, ci_high)`` over the scored scenarios; ``None`` if none was scored.
    scored : tuple of str
        The scenarios that entered the overall score.
    log_boot : dict
        ``name -> log`` of the resampled scenario scores ``(n_boot,)``, and ``"overall"`` the
        log of the resampled overall score (for paired comparisons, :func:`compare`).
    """

    per_scenario: dict[str, tuple[float, float, float]]
    per_condition: dict[str, dict[str, float]]
    overall: tuple[float, float, float] | None
    scored: tuple[str, ...]
    log_boot: dict[str, FloatArray] = field(default_factory=dict, repr=False)


def _check(name: str, cond: str, a: FloatArray, b: FloatArray) -> None:
    if a.shape != b.shape or a.ndim != 1 or a.size == 0:
        raise ValueError(
            f"scenario {name!r}, condition {cond!r}: the agent ran {a.size} episodes, the reference {b.size}; "
            "both must run the same (at least one) episodes"
        )
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and np.all(a > 0) and np.all(b > 0)):
        raise ValueError(f"scenario {name!r}, condition {cond!r}: costs J must be finite and > 0 to form a ratio")


def _scenario(
    name: str, agent: ConditionCosts, ref: ConditionCosts, n_boot: int
) -> tuple[float, dict[str, float], FloatArray]:
    if set(agent) != set(ref) or not agent:
        raise ValueError(
            f"scenario {name!r}: the agent ran conditions {sorted(agent)}, the reference {sorted(ref)}; "
            "both must run the same (non-empty) conditions"
        )
    sizes = {np.asarray(c).size for c in agent.values()}
    common = sizes.pop() if len(sizes) == 1 else None
    shared = condition_indices(name, None, common, n_boot) if common else None
    ratios: dict[str, float] = {}
    log_boot = np.zeros(n_boot)
    for cond, costs in agent.items():
        a = np.asarray(costs, dtype=np.float64)
        b = np.asarray(ref[cond], dtype=np.float64)
        _check(name, cond, a, b)
        idx = shared if shared is not None else condition_indices(name, cond, a.size, n_boot)
        ratios[cond] = float(np.mean(b) / np.mean(a))
        log_boot += np.log(np.mean(b[idx], axis=1) / np.mean(a[idx], axis=1))
    score = math.exp(math.fsum(math.log(r) for r in ratios.values()) / len(ratios))
    return score, ratios, log_boot / len(ratios)


def score_agent(
    agent_costs: Mapping[str, ConditionCosts | None],
    reference_costs: Mapping[str, ConditionCosts | None],
    n_boot: int = N_BOOTSTRAP,
) -> ScoreResult:
    """Per-condition, per-scenario and overall scores of one agent from per-episode costs ``J``.

    Parameters
    ----------
    agent_costs, reference_costs : mapping scenario -> (mapping condition -> per-episode J) or None (n/a)
        The agent's and the reference (MRAC) agent's costs, episodes in the same order.
    n_boot : int
        Bootstrap resamples.

    Examples
    --------
    >>> j = {"sine": {"ω=0.5": np.array([1.0, 2.0]), "ω=1": np.array([10.0, 20.0])}}
    >>> half = {"sine": {"ω=0.5": np.array([2.0, 4.0]), "ω=1": np.array([10.0, 20.0])}}
    >>> r = score_agent(half, j)
    >>> r.per_condition["sine"], round(r.per_scenario["sine"][0], 4)
    ({'ω=0.5': 0.5, 'ω=1': 1.0}, 0.7071)
    """
    per: dict[str, tuple[float, float, float]] = {}
    per_cond: dict[str, dict[str, float]] = {}
    boots: dict[str, FloatArray] = {}
    for name, costs in agent_costs.items():
        ref = reference_costs.get(name)
        if costs is None or ref is None:
            continue
        score, ratios, log_boot = _scenario(name, costs, ref, n_boot)
        lo, hi = np.exp(np.percentile(log_boot, [2.5, 97.5]))
        per[name] = (score, float(min(lo, score)), float(max(hi, score)))
        per_cond[name] = ratios
        boots[name] = log_boot
    scored = tuple(per)
    if not per:
        return ScoreResult(per, per_cond, None, scored, boots)
    overall = math.exp(math.fsum(math.log(v[0]) for v in per.values()) / len(per))
    log_overall = np.mean(np.stack([boots[n] for n in scored]), axis=0)
    lo, hi = np.exp(np.percentile(log_overall, [2.5, 97.5]))
    boots["overall"] = log_overall
    return ScoreResult(per, per_cond, (overall, float(min(lo, overall)), float(max(hi, overall))), scored, boots)


def compare(a: ScoreResult, b: ScoreResult, key: str = "overall") -> tuple[float, float, float] | None:
    """Paired ratio ``score(a) / score(b)`` on ``key`` (a scenario or ``"overall"``) with its 95 % interval.

    ``None`` when either agent lacks that score, or when the two overall scores were taken over
    different scenarios (not comparable). The difference is resolved when the interval excludes 1.

    >>> j = {"s": {"c": np.array([1.0, 2.0, 3.0])}}
    >>> compare(score_agent(j, j), score_agent({"s": {"c": np.array([2.0, 4.0, 6.0])}}, j))
    (2.0, 2.0, 2.0)
    """
    if key not in a.log_boot or key not in b.log_boot:
        return None
    if key == "overall":
        if a.overall is None or b.overall is None or a.scored != b.scored:
            return None
        point = a.overall[0] / b.overall[0]
    else:
        point = a.per_scenario[key][0] / b.per_scenario[key][0]
    lo, hi = np.exp(np.percentile(a.log_boot[key] - b.log_boot[key], [2.5, 97.5]))
    return float(point), float(min(lo, point)), float(max(hi, point))
