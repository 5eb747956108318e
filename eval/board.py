"""A finished evaluation as data: per-agent results, scores, the JSON-ready document and its manifest.

:func:`build_document` turns the runs of every agent into the document that
``leaderboard.json`` holds (layout :data:`eval.schema.LEADERBOARD_SCHEMA`): per-condition cost
ratios, per-scenario and overall scores against MRAC (:mod:`eval.scoring`), which score
differences the paired intervals resolve, the metrics, the frequency analysis and the manifest.
"""

from __future__ import annotations

import datetime as dt
import itertools
import math
import os
import platform
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import segway_env
from eval.frequency import FrequencyReport
from eval.metrics import CVAR_ALPHA, FALL_COST_RATE, summarize
from eval.provenance import git_state, package_versions
from eval.rare import PRECISION, rare_event_table
from eval.registry import ENV_IDS, KINDS, REFERENCE_AGENT, UNSPECIFIED
from eval.runner import NotRun, ScenarioRun
from eval.scenarios import MASS_GRID, TRAINING_RANGE, Scenario
from eval.scoring import BOOTSTRAP_SEED, N_BOOTSTRAP, ScoreResult, compare, condition_indices, score_agent
from eval.seeds import seed_spread
from eval.versus import learned_vs_classical

__all__ = ["LIMITS", "AgentResult", "Board", "build_document"]

#: The board's own limits, printed in LEADERBOARD.md.
LIMITS: tuple[str, ...] = (
    "Intervals are 95 % paired bootstrap percentiles over the seeds of each scenario (16 or more episodes, split "
    "over its conditions); the section 'Which differences are resolved' lists the pairs whose paired interval "
    "excludes 1. Scores closer than that are not distinguishable.",
    "Fresh-seed scores come from fewer seeds than the published ones (a quarter per condition by default), so "
    "their intervals are wider; tilt-edge and heavy-step start from fixed states, so there the fresh seeds change "
    "only the sensor noise of agents that observe some.",
    "Every number is for the simulated model (rigid rod on a cart, upright-linearised classical designs); "
    "it says nothing about a real Segway.",
    "Deterministic actions; stochastic learned policies are scored on their mean action.",
    f"A fall is charged {FALL_COST_RATE:g} per s for the remaining time, so falls dominate J wherever they occur.",
    "Frequency analysis is linear, sampled-data (zero-order hold at the control period) for every controller that "
    "runs at it; learned agents are linearised by finite differences at their own equilibrium, valid for "
    "stateless policies only; MRAC is analysed frozen at its initial gains.",
    "Sanity rows (balance-only, zero-force) are probes, not contenders: they show what ignoring the reference, "
    "or doing nothing, scores.",
    "Results are comparable only for the same env version and scenario versions (listed below).",
)


@dataclass
class AgentResult:
    """Everything the board knows about one agent."""

    name: str
    env_id: str
    #: One of :data:`eval.registry.KINDS`, or :data:`eval.registry.UNSPECIFIED` (:func:`eval.registry.agent_kind`).
    kind: str = UNSPECIFIED
    runs: dict[str, ScenarioRun | NotRun] = field(default_factory=dict)
    #: The runs on the fresh seeds drawn at run time (:mod:`eval.fresh`); empty when not run.
    fresh_runs: dict[str, ScenarioRun | NotRun] = field(default_factory=dict)
    frequency: FrequencyReport | None = None
    frequency_error: str | None = None
    #: :func:`eval.adaptation.adaptation_gain` of an agent with a frozen twin (MRAC), else ``None``.
    adaptation: dict[str, Any] | None = None
    #: This agent's training-seed label and the runs of its other seeds (:mod:`eval.seeds`), if it has any.
    seed_label: str | None = None
    seed_runs: dict[str, dict[str, ScenarioRun | NotRun]] = field(default_factory=dict)
    #: A learned agent's training budget (:func:`agents.budget.training_budget`), else ``None``.
    training: dict[str, float] | None = None


@dataclass
class Board:
    """A finished evaluation: per-agent results, the JSON-ready document and the wall time."""

    agents: list[AgentResult]
    scenarios: list[Scenario]
    document: dict[str, Any]
    wall_time: float


def _clean(v: Any) -> Any:
    """JSON-ready: NaN/inf -> None, numpy scalars -> Python."""
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return f if math.isfinite(f) else None
    return v


def _conditions(run: ScenarioRun, ratios: dict[str, float] | None) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for cond in run.scenario.conditions:
        eps = [e for e in run.episodes if e.spec.condition == cond]
        entry: dict[str, Any] = {
            "score": None if ratios is None else ratios.get(cond),
            "rider_mass": eps[0].spec.rider_mass,
            "in_training_range": eps[0].spec.in_training_range,
            "episodes": len(eps),
            "fall_rate": float(np.mean([bool(e.metrics["fell"]) for e in eps])),
        }
        for key in ("J", "rmse", "max_tilt", "overshoot", "settling_time", "amplitude_ratio", "phase_lag", "tilt_gain"):
            vals = np.asarray([float(e.metrics[key]) for e in eps])
            fin = vals[np.isfinite(vals)]
            entry[key] = float(np.mean(fin)) if fin.size else None
        out[cond] = entry
    return out


def manifest(
    agents: list[AgentResult],
    scenarios: list[Scenario],
    wall_time: float,
    argv: Sequence[str] | None,
    fresh: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The board's manifest; ``fresh`` describes the fresh-seed draw (:mod:`eval.fresh`), ``None`` if none ran."""
    envs = {}
    ids = {a.env_id for a in agents} | set(ENV_IDS)
    for env_id in sorted(ids | {s.env_id_for(i) for s in scenarios for i in ids}):
        spec = gym.spec(env_id)
        env: Any = gym.make(env_id, disable_env_checker=True).unwrapped
        envs[env_id] = {
            "version": spec.version,
            "entry_point": str(spec.entry_point),
            "max_episode_steps": spec.max_episode_steps,
            "kwargs": {k: repr(v) for k, v in spec.kwargs.items()},
            "dt_s": env.dt,
            "max_force_N": env.max_force,
            "fall_angle_rad": env.fall_angle,
            "track_limit_m": env.track_limit,
            "sensor_noise_std": env.sensor_noise_std.tolist(),
            "cost_weights": asdict(env.weights),
        }
        env.close()
    return {
        "generated_utc": dt.datetime.now(dt.timezone.utc).replace(microsecond=0).isoformat(),
        "command": list(argv) if argv is not None else None,
        "wall_time_s": round(wall_time, 2),
        "reference_agent": REFERENCE_AGENT,
        "envs": envs,
        "params": asdict(segway_env.SegwayParams()),
        "mass_grid_kg": list(MASS_GRID),
        "training_range_kg": [TRAINING_RANGE.low, TRAINING_RANGE.high],
        "fall_cost_rate_per_s": FALL_COST_RATE,
        "cvar_alpha": CVAR_ALPHA,
        "bootstrap": {
            "resamples": N_BOOTSTRAP,
            "seed": BOOTSTRAP_SEED,
            "interval": "95 % percentile, paired, seed positions resampled jointly over a scenario's conditions",
        },
        "scoring": "per scenario: geometric mean over conditions of mean J_c(mrac) / mean J_c(agent); "
        "overall: geometric mean over scenarios",
        "kinds": list(KINDS),
        "sanity_agents": [a.name for a in agents if a.kind == "sanity"],
        "scenarios": [s.manifest() for s in scenarios],
        "fresh_seeds": fresh,
        "agents": [{"name": a.name, "env_id": a.env_id, "kind": a.kind} for a in agents],
        "packages": package_versions(),
        "git": git_state(),
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(),
        },
        "limits": list(LIMITS),
    }


def _resolved(order: list[str], scores: dict[str, ScoreResult], key: str) -> list[dict[str, Any]]:
    """Paired comparison of each agent with the next one in ``order`` (ranked by their score on ``key``)."""
    out = []
    for hi, lo in itertools.pairwise(order):
        c = compare(scores[hi], scores[lo], key)
        if c is None:
            continue
        out.append({"better": hi, "worse": lo, "ratio": c[0], "ratio_ci": [c[1], c[2]], "resolved": c[1] > 1.0})
    return out


def _costs(runs: dict[str, ScenarioRun | NotRun], scenarios: list[Scenario]) -> dict[str, Any]:
    return {s.name: (r.condition_costs if isinstance(r := runs.get(s.name), ScenarioRun) else None) for s in scenarios}


def _fell(run: ScenarioRun) -> float:
    return float(np.mean([bool(e.metrics["fell"]) for e in run.episodes]))


def _fresh(a: AgentResult, scenarios: list[Scenario], ref_costs: dict[str, Any]) -> dict[str, Any]:
    """A row's scores on the fresh seeds (:mod:`eval.fresh`), overall and per scenario."""
    score = score_agent(_costs(a.fresh_runs, scenarios), ref_costs)
    per: dict[str, Any] = {}
    for s in scenarios:
        run, sc = a.fresh_runs.get(s.name), score.per_scenario.get(s.name)
        if isinstance(run, ScenarioRun):
            per[s.name] = {
                "score": sc[0] if sc else None,
                "score_ci": [sc[1], sc[2]] if sc else None,
                "episodes": len(run.episodes),
                "fall_rate": _fell(run),
            }
    return {
        "score": score.overall[0] if score.overall else None,
        "score_ci": [score.overall[1], score.overall[2]] if score.overall else None,
        "scenarios": per,
    }


def _normaliser(ref: AgentResult | None, runs_of: str, scenarios: list[Scenario]) -> dict[str, Any]:
    runs = {} if ref is None else getattr(ref, runs_of)
    return {
        s.name: (r.condition_costs, _fell(r)) if isinstance(r := runs.get(s.name), ScenarioRun) else None
        for s in scenarios
    }


def build_document(agents: list[AgentResult], scenarios: list[Scenario], manifest: dict[str, Any]) -> dict[str, Any]:
    """The JSON-ready document of a board: ranked rows, resolved differences and the manifest.

    Besides the rows it holds the best learned row against the best classical one
    (:mod:`eval.versus`) and the normaliser's precision per scenario (:mod:`eval.rare`); rows
    carry their fresh-seed scores where the board ran fresh seeds (:mod:`eval.fresh`).
    """
    by_name = {a.name: a for a in agents}
    ref = by_name.get(REFERENCE_AGENT)
    ref_costs = _costs(ref.runs, scenarios) if ref is not None else {s.name: None for s in scenarios}
    fresh_ref = _costs(ref.fresh_runs, scenarios) if ref is not None else {s.name: None for s in scenarios}
    rows = []
    scores: dict[str, ScoreResult] = {}
    for a in agents:
        score = scores[a.name] = score_agent(_costs(a.runs, scenarios), ref_costs)
        scen: dict[str, Any] = {}
        for s in scenarios:
            run = a.runs.get(s.name)
            if not isinstance(run, ScenarioRun):
                scen[s.name] = {
                    "status": "n/a",
                    "reason": str(run) if run is not None else "not run",
                    "score": None,
                    "score_ci": None,
                }
                continue
            idx = condition_indices(s.name, s.name, len(run.episodes))
            sc = score.per_scenario.get(s.name)
            scen[s.name] = {
                "status": "ok",
                "version": s.version,
                "score": sc[0] if sc else None,
                "score_ci": [sc[1], sc[2]] if sc else None,
                **summarize([e.metrics for e in run.episodes], idx),
                "conditions": _conditions(run, score.per_condition.get(s.name)),
                "episodes_detail": [e.row() for e in run.episodes],
            }
        row: dict[str, Any] = {
            "agent": a.name,
            "env_id": a.env_id,
            "kind": a.kind,
            "sanity": a.kind == "sanity",
            "score": score.overall[0] if score.overall else None,
            "score_ci": [score.overall[1], score.overall[2]] if score.overall else None,
            "scenarios_scored": len(score.scored),
            "scenarios": scen,
            "frequency": a.frequency.summary() if a.frequency is not None else {"source": a.frequency_error},
        }
        if a.fresh_runs:
            row["fresh"] = _fresh(a, scenarios, fresh_ref)
        if a.adaptation is not None:
            row["adaptation"] = a.adaptation
        if a.training is not None:
            row["training"] = a.training
        if a.seed_runs:
            others = {label: score_agent(_costs(runs, scenarios), ref_costs) for label, runs in a.seed_runs.items()}
            spread = seed_spread(a.seed_label or "shipped", score, others)
            if spread is not None:
                row["seeds"] = spread
        rows.append(row)
    rows.sort(key=lambda r: (r["score"] is None, -(r["score"] or 0.0)))
    resolved: dict[str, Any] = {
        "overall": _resolved([r["agent"] for r in rows if r["score"] is not None], scores, "overall")
    }
    for s in scenarios:
        ranked = [r for r in rows if r["scenarios"][s.name]["score"] is not None]
        ranked.sort(key=lambda r: -r["scenarios"][s.name]["score"])
        resolved[s.name] = _resolved([r["agent"] for r in ranked], scores, s.name)
    keys = ["overall", *(s.name for s in scenarios)]
    document: dict[str, Any] = _clean(
        {
            "manifest": manifest,
            "rows": rows,
            "resolved": resolved,
            "learned_vs_classical": learned_vs_classical(rows, scores, keys),
            "rare_events": {
                "bound": PRECISION,
                "scenarios": rare_event_table(
                    _normaliser(ref, "runs", scenarios), _normaliser(ref, "fresh_runs", scenarios)
                ),
            },
        }
    )
    return document
