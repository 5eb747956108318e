"""Adaptation gain: what an adaptive agent's adaptation buys over its own frozen twin, per condition.

For an agent with a ``frozen_twin()`` method (:class:`baselines.MRACAgent`: the same controller
with every learning rate 0, i.e. the LQR), the gain on a condition is
``J(frozen twin) / J(agent)``, both means over the same seeded episodes of that condition: above
1 the adaptation lowers the tracking cost, below 1 it raises it. Measured on the scenarios where
the rider differs from the design (:data:`ADAPTATION_SCENARIOS`); the summary is the geometric
mean over the conditions whose rider mass is not the nominal one.

Intervals: the board's paired bootstrap (:func:`eval.scoring.condition_indices`, the scenario's
shared seed positions): a resample draws seed positions with replacement and applies them to the
agent and its twin alike, per condition, and to every condition of a scenario at once; the 95 %
interval is the 2.5–97.5 % percentile of the resampled gains and of the resampled summary.

The ceiling: :class:`baselines.OracleLQRAgent`, the LQR designed for each episode's true rider mass
(switched at a mass step), run on the same episodes. ``J(frozen twin) / J(oracle)`` is what knowing
the rider could buy the frozen design by gain scheduling alone; it is reported beside the gain
(``oracle_gain``, ``oracle_summary``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from eval.runner import NotRun, ScenarioRun, run_scenario
from eval.scenario import EpisodeSpec
from eval.scenarios import NOMINAL_MASS
from eval.scoring import condition_indices

__all__ = ["ADAPTATION_SCENARIOS", "adaptation_gain", "adaptation_markdown", "oracle_schedule"]

#: Scenarios with a rider other than the design's: the mass sweep and the mid-episode mass step.
ADAPTATION_SCENARIOS = ("mass-sweep", "mass-step")


def _condition_costs(run: ScenarioRun) -> dict[str, tuple[np.ndarray, float]]:
    """Per-episode ``J`` and the (first episode's) rider mass of every condition, in episode order."""
    costs: dict[str, list[float]] = {}
    mass: dict[str, float] = {}
    for ep in run.episodes:
        costs.setdefault(ep.spec.condition, []).append(float(ep.metrics["J"]))
        mass.setdefault(ep.spec.condition, float(ep.spec.rider_mass))
    return {c: (np.asarray(v, dtype=np.float64), mass[c]) for c, v in costs.items()}


def oracle_schedule(spec: EpisodeSpec) -> list[tuple[float, float]]:
    """The ``(time s, rider mass kg)`` schedule of an episode: its mass, then the mass after its ``mass_step``."""
    schedule = [(0.0, float(spec.rider_mass))]
    step = spec.env_kwargs.get("mass_step")
    if step is not None:
        schedule.append((float(step.time), float(spec.rider_mass + step.delta)))
    return schedule


def _oracle_costs(run: ScenarioRun) -> dict[str, np.ndarray]:
    """Per-episode ``J`` of :class:`baselines.OracleLQRAgent` on every condition of ``run``'s scenario."""
    from baselines import OracleLQRAgent

    by_condition: dict[str, list[EpisodeSpec]] = {}
    for ep in run.episodes:
        by_condition.setdefault(ep.spec.condition, []).append(ep.spec)
    out = {}
    for cond, specs in by_condition.items():
        oracle = run_scenario(OracleLQRAgent(oracle_schedule(specs[0])), run.scenario, episodes=specs)
        out[cond] = oracle.costs
    return out


def _geomean(values: list[float]) -> float:
    return math.exp(float(np.mean([math.log(v) for v in values])))


def _interval(samples: np.ndarray) -> list[float]:
    return [float(np.percentile(samples, 2.5)), float(np.percentile(samples, 97.5))]


def adaptation_gain(agent: Any, runs: Mapping[str, ScenarioRun | NotRun]) -> dict[str, Any] | None:
    """Per-condition ``J_frozen / J_adaptive`` on the agent's own runs of :data:`ADAPTATION_SCENARIOS`.

    ``None`` for an agent without ``frozen_twin()`` or without any of those runs. The frozen twin
    is run here on exactly the scenarios (and seeds) of ``runs``.
    """
    make_twin = getattr(agent, "frozen_twin", None)
    if not callable(make_twin):
        return None
    conditions: list[dict[str, Any]] = []
    resampled: list[np.ndarray] = []  # per condition, the gain of every bootstrap resample
    resampled_oracle: list[np.ndarray] = []
    for name in ADAPTATION_SCENARIOS:
        run = runs.get(name)
        if not isinstance(run, ScenarioRun):
            continue
        frozen = _condition_costs(run_scenario(make_twin(), run.scenario))
        oracle = _oracle_costs(run)
        for cond, (j_adaptive, mass) in _condition_costs(run).items():
            j_frozen, j_oracle = frozen[cond][0], oracle[cond]
            idx = condition_indices(name, None, len(j_adaptive))
            boot = j_frozen[idx].mean(axis=1) / j_adaptive[idx].mean(axis=1)
            boot_oracle = j_frozen[idx].mean(axis=1) / j_oracle[idx].mean(axis=1)
            conditions.append(
                {
                    "scenario": name,
                    "condition": cond,
                    "rider_mass": mass,
                    "J_frozen": float(j_frozen.mean()),
                    "J_adaptive": float(j_adaptive.mean()),
                    "gain": float(j_frozen.mean() / j_adaptive.mean()),
                    "ci": _interval(boot),
                    "J_oracle": float(j_oracle.mean()),
                    "oracle_gain": float(j_frozen.mean() / j_oracle.mean()),
                    "oracle_ci": _interval(boot_oracle),
                }
            )
            resampled.append(boot)
            resampled_oracle.append(boot_oracle)
    if not conditions:
        return None
    # mass-step starts at the nominal rider and changes it: every one of its conditions is off-nominal.
    off = [i for i, c in enumerate(conditions) if c["scenario"] == "mass-step" or c["rider_mass"] != NOMINAL_MASS]
    if not off:
        return {"summary": None, "summary_ci": None, "conditions": conditions}

    def boot_summary(samples: list[np.ndarray]) -> list[float]:
        return _interval(np.exp(np.mean(np.log(np.stack([samples[i] for i in off])), axis=0)))

    return {
        "summary": _geomean([conditions[i]["gain"] for i in off]),
        "summary_ci": boot_summary(resampled),
        "oracle_summary": _geomean([conditions[i]["oracle_gain"] for i in off]),
        "oracle_summary_ci": boot_summary(resampled_oracle),
        "conditions": conditions,
    }


def adaptation_markdown(rows: list[dict[str, Any]]) -> list[str]:
    """The board's "Adaptation gain" section for every row with an ``adaptation`` entry (else nothing)."""
    rows = [r for r in rows if r.get("adaptation")]
    if not rows:
        return []
    out = [
        "",
        "## Adaptation gain: J(frozen twin) / J(adaptive), per condition",
        "",
        "The frozen twin is the same agent with its learning rates at 0 (for MRAC: the LQR). Above 1 the "
        "adaptation lowers the cost; summary: geometric mean over the off-nominal conditions. Brackets: 95 % "
        "paired bootstrap interval over the seeds (the board's resamples). The ceiling: the oracle gain "
        "schedule, an LQR designed for each episode's true rider mass (told the mass, which no agent is), "
        "J(frozen twin) / J(oracle) on the same episodes: what knowing the rider could buy the frozen design.",
        "",
        "| agent | scenario | condition | J frozen | J adaptive | gain [95 % CI] | J oracle | oracle gain [95 % CI] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        for c in r["adaptation"]["conditions"]:
            oracle = (
                f"{c['J_oracle']:.4g} | {c['oracle_gain']:.3f}{_ci(c.get('oracle_ci'))}" if "J_oracle" in c else " | "
            )
            out.append(
                f"| {r['agent']} | {c['scenario']} | {c['condition']} | {c['J_frozen']:.4g} | "
                f"{c['J_adaptive']:.4g} | {c['gain']:.3f}{_ci(c.get('ci'))} | {oracle} |"
            )
        summary = r["adaptation"]["summary"]
        if summary is not None:
            ci = _ci(r["adaptation"].get("summary_ci"))
            ceiling = r["adaptation"].get("oracle_summary")
            top = f"**{ceiling:.3f}**{_ci(r['adaptation'].get('oracle_summary_ci'))}" if ceiling is not None else ""
            out.append(f"| {r['agent']} | **summary** | off-nominal | | | **{summary:.3f}**{ci} | | {top} |")
    return out


def _ci(ci: Any) -> str:
    """`` [lo, hi]`` of a stored interval (3 decimals), or nothing for a row written without one."""
    return f" [{ci[0]:.3f}, {ci[1]:.3f}]" if ci else ""
