"""The leaderboard: every agent on every scenario, scored against MRAC, written with its manifest.

:func:`run_leaderboard` evaluates agents (registered names, SB3 files or objects) on scenarios,
runs the frequency analysis of each agent and returns a :class:`Board`; :func:`write_board` writes
``LEADERBOARD.md``, ``leaderboard.csv``, ``leaderboard.json`` and the PNG plots into a folder,
every file atomically (:mod:`eval.atomic`). The JSON layout is :data:`eval.schema.LEADERBOARD_SCHEMA`.
"""

from __future__ import annotations

import csv
import datetime as dt
import io
import math
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import segway_env
from eval.adaptation import adaptation_gain, adaptation_markdown
from eval.atomic import write_json, write_text
from eval.frequency import FrequencyReport, analyse_agent
from eval.metrics import CVAR_ALPHA, FALL_COST_RATE, METRIC_NAMES, summarize
from eval.provenance import git_state, package_versions
from eval.registry import REFERENCE_AGENT, agent_env_id, agent_name, agent_names, resolve_agent
from eval.runner import ScenarioNotApplicable, ScenarioRun, run_scenario
from eval.scenarios import MASS_GRID, SCENARIO_NAMES, TRAINING_RANGE, Scenario, get_scenario, scenario_with_episodes
from eval.scoring import BOOTSTRAP_SEED, N_BOOTSTRAP, scenario_indices, score_agent

__all__ = ["DEFAULT_AGENTS", "LIMITS", "Board", "Progress", "run_leaderboard", "write_board"]

#: The agents of the default leaderboard (the reference agent MRAC among them).
DEFAULT_AGENTS: tuple[str, ...] = ("lqr", "kalman-lqr", "mrac", "pid")

#: The board's own limits, printed in LEADERBOARD.md.
LIMITS: tuple[str, ...] = (
    "Few seeds per condition (see the manifest): intervals are bootstrap percentiles over a handful of episodes "
    "and are wide; scores closer than their intervals are not distinguishable.",
    "Every number is for the simulated model (rigid rod on a cart, upright-linearised classical designs); "
    "it says nothing about a real Segway.",
    "Deterministic actions; stochastic learned policies are scored on their mean action.",
    f"A fall is charged {FALL_COST_RATE:g} per s for the remaining time, so falls dominate J wherever they occur.",
    "Frequency analysis is linear (upright equilibrium); learned agents are linearised by finite differences at "
    "observation 0, valid for stateless policies only.",
    "Results are comparable only for the same env version and scenario versions (listed below).",
)


class Progress:
    """A plain-text progress bar on stderr (no dependency); ``total`` in env steps."""

    def __init__(self, total: int, enabled: bool = True, width: int = 30) -> None:
        self.total = max(1, total)
        self.done = 0
        self.enabled = enabled
        self.width = width
        self.label = ""
        self._last = -1.0
        self._last_frac = -1.0
        self._tty = sys.stderr.isatty()
        self._start = time.perf_counter()

    def update(self, steps: int) -> None:
        """Count ``steps`` more env steps."""
        self.done = min(self.total, self.done + steps)
        self._draw()

    def advance_to(self, done: int) -> None:
        """Jump to ``done`` steps (episodes that fell early finish their share at once)."""
        self.done = min(self.total, max(self.done, done))
        self._draw(force=True)

    def redraw(self) -> None:
        """Draw the bar now (after a label change)."""
        self._draw(force=True)

    def _draw(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        frac = self.done / self.total
        if self._tty:
            if not force and now - self._last < 0.2:
                return
        elif frac - self._last_frac < 0.1 and not (frac >= 1.0 > self._last_frac):
            return  # a log file gets one line per 10 %, not a redraw every 0.2 s
        self._last = now
        self._last_frac = frac
        bar = "#" * int(frac * self.width)
        line = f"[{bar:<{self.width}}] {100 * frac:5.1f}% {now - self._start:6.1f} s  {self.label[:40]:<40}"
        sys.stderr.write(f"\r{line}" if self._tty else f"{line.rstrip()}\n")
        sys.stderr.flush()

    def close(self) -> None:
        """Finish the line."""
        if self.enabled:
            self.advance_to(self.total)
            if self._tty:
                sys.stderr.write("\n")
            sys.stderr.flush()


@dataclass
class AgentResult:
    """Everything the board knows about one agent."""

    name: str
    env_id: str
    runs: dict[str, ScenarioRun | str] = field(default_factory=dict)
    frequency: FrequencyReport | None = None
    frequency_error: str | None = None
    adaptation: dict[str, Any] | None = None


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


def _conditions(run: ScenarioRun) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for cond in run.scenario.conditions:
        eps = [e for e in run.episodes if e.spec.condition == cond]
        entry: dict[str, Any] = {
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


def _manifest(
    agents: list[AgentResult], scenarios: list[Scenario], wall_time: float, argv: Sequence[str] | None
) -> dict[str, Any]:
    envs = {}
    ids = {a.env_id for a in agents} | {"Segway-v0", "SegwayMeasured-v0"}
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
        "bootstrap": {"resamples": N_BOOTSTRAP, "seed": BOOTSTRAP_SEED, "interval": "95 % percentile, paired"},
        "scenarios": [s.manifest() for s in scenarios],
        "agents": [{"name": a.name, "env_id": a.env_id} for a in agents],
        "packages": package_versions(),
        "git": git_state(),
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(),
        },
        "limits": list(LIMITS),
    }


def _document(agents: list[AgentResult], scenarios: list[Scenario], manifest: dict[str, Any]) -> dict[str, Any]:
    by_name = {a.name: a for a in agents}
    ref = by_name.get(REFERENCE_AGENT)

    def costs(a: AgentResult) -> dict[str, Any]:
        return {s.name: (r.costs if isinstance(r := a.runs.get(s.name), ScenarioRun) else None) for s in scenarios}

    ref_costs = costs(ref) if ref is not None else {s.name: None for s in scenarios}
    rows = []
    for a in agents:
        score = score_agent(costs(a), ref_costs)
        scen: dict[str, Any] = {}
        for s in scenarios:
            run = a.runs.get(s.name)
            if not isinstance(run, ScenarioRun):
                scen[s.name] = {"status": "n/a", "reason": run or "not run", "score": None, "score_ci": None}
                continue
            idx = scenario_indices(s.name, len(run.episodes))
            sc = score.per_scenario.get(s.name)
            scen[s.name] = {
                "status": "ok",
                "version": s.version,
                "score": sc[0] if sc else None,
                "score_ci": [sc[1], sc[2]] if sc else None,
                **summarize([e.metrics for e in run.episodes], idx),
                "conditions": _conditions(run),
                "episodes_detail": [e.row() for e in run.episodes],
            }
        row: dict[str, Any] = {
            "agent": a.name,
            "env_id": a.env_id,
            "score": score.overall[0] if score.overall else None,
            "score_ci": [score.overall[1], score.overall[2]] if score.overall else None,
            "scenarios_scored": len(score.scored),
            "scenarios": scen,
            "frequency": a.frequency.summary() if a.frequency is not None else {"source": a.frequency_error},
        }
        if a.adaptation is not None:
            row["adaptation"] = a.adaptation
        rows.append(row)
    rows.sort(key=lambda r: (r["score"] is None, -(r["score"] or 0.0)))
    document: dict[str, Any] = _clean({"manifest": manifest, "rows": rows})
    return document


def run_leaderboard(
    agents: Sequence[Any] | None = None,
    scenarios: Sequence[str | Scenario] = SCENARIO_NAMES,
    *,
    episodes: int | None = None,
    frequency: bool = True,
    progress: bool = True,
    argv: Sequence[str] | None = None,
    log: Callable[[str], None] | None = None,
) -> Board:
    """Evaluate ``agents`` on ``scenarios`` and score them against MRAC.

    Parameters
    ----------
    agents : sequence, optional
        Registered names, run directories, SB3 ``.zip`` paths, ``module:attribute`` or agent
        objects; default every registered agent (:func:`eval.registry.agent_names`). The
        reference agent (``mrac``) is added when missing, since every score needs it.
    scenarios : sequence
        Scenario names (or :class:`Scenario` objects).
    episodes : int, optional
        Seeds per condition, overriding each scenario's default.
    frequency : bool
        Run the frequency analysis of every agent.
    progress : bool
        Show the progress bar on stderr.
    argv : sequence of str, optional
        The command line, recorded in the manifest.
    log : callable, optional
        Receives warnings (an agent that failed a scenario).
    """
    start = time.perf_counter()
    specs = list(agent_names() if agents is None else agents)
    if not any(s == REFERENCE_AGENT for s in specs if isinstance(s, str)):
        specs.append(REFERENCE_AGENT)
    built = [resolve_agent(s) for s in specs]
    names = [
        agent_name(a) if not isinstance(s, str) or s.endswith(".zip") or ":" in s else s
        for s, a in zip(specs, built, strict=True)
    ]
    if len(set(names)) != len(names):
        raise ValueError(f"agent names must be distinct, got {names}")
    scen = [s if isinstance(s, Scenario) else get_scenario(s) for s in scenarios]
    if episodes is not None:
        scen = [scenario_with_episodes(s, episodes) for s in scen]
    results = [AgentResult(n, agent_env_id(a)) for n, a in zip(names, built, strict=True)]
    total = sum(len(s.episodes) * round(s.duration / segway_env.DT) for s in scen) * len(built)
    bar = Progress(total, enabled=progress)
    done = 0
    try:
        for res, agent in zip(results, built, strict=True):
            for s in scen:
                bar.label = f"{res.name} / {s.name}"
                try:
                    res.runs[s.name] = run_scenario(agent, s, progress=bar.update)
                except ScenarioNotApplicable as exc:
                    res.runs[s.name] = f"n/a: {exc}"
                except Exception as exc:  # one broken agent must not take the whole board down
                    res.runs[s.name] = f"n/a: {type(exc).__name__}: {exc}"
                    if log is not None:
                        log(f"warning: {res.name} failed on {s.name}: {type(exc).__name__}: {exc}")
                done += len(s.episodes) * round(s.duration / segway_env.DT)
                bar.advance_to(done)
            res.adaptation = adaptation_gain(agent, res.runs)
            if frequency:
                bar.label = f"{res.name} / frequency analysis"
                bar.redraw()
                try:
                    res.frequency = analyse_agent(agent)
                except Exception as exc:
                    res.frequency_error = f"n/a: {type(exc).__name__}: {exc}"
                    if log is not None:
                        log(f"warning: frequency analysis of {res.name} failed: {exc}")
    finally:
        bar.close()
    wall = time.perf_counter() - start
    manifest = _manifest(results, scen, wall, argv)
    return Board(results, scen, _document(results, scen, manifest), wall)


# ---------------------------------------------------------------------------------------------- writers
def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        if not math.isfinite(v):
            return "∞" if v > 0 else "—"
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.3e}"
    return str(v)


def _score_cell(entry: dict[str, Any]) -> str:
    if entry.get("score") is None:
        return "n/a"
    lo, hi = entry["score_ci"]
    return f"{entry['score']:.3f} [{lo:.2f}, {hi:.2f}]"


CSV_FIELDS = [
    "agent",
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
]


def board_csv(document: dict[str, Any]) -> str:
    """``leaderboard.csv``: one row per (agent, scenario) plus one ``overall`` row per agent."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, lineterminator="\n")
    w.writeheader()
    for row in document["rows"]:
        ci = row["score_ci"] or [None, None]
        w.writerow(
            {
                "agent": row["agent"],
                "env_id": row["env_id"],
                "scenario": "overall",
                "status": "ok" if row["score"] else "n/a",
                "score": row["score"],
                "score_ci_low": ci[0],
                "score_ci_high": ci[1],
            }
        )
        for name, s in row["scenarios"].items():
            rec: dict[str, Any] = {
                "agent": row["agent"],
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
            w.writerow(rec)
    return buf.getvalue()


def _sim_to_sim_section(rows: list[dict[str, Any]], scen: list[str]) -> list[str]:
    """Sim-to-sim: each agent's ``step`` (Lagrangian) against ``rigid-body`` and ``rough-terrain`` (issue 7)."""
    worlds = [w for w in ("rigid-body", "rough-terrain") if w in scen]
    if "step" not in scen or not worlds:
        return []
    out = [
        "",
        "## Sim-to-sim: from the Lagrangian model to pymunk physics",
        "",
        "`step` runs on the hand-derived Lagrangian model (RK4); `rigid-body` runs the same seeded episodes on "
        "pymunk bodies and joints (`SegwayRigid-v0`); `rough-terrain` drives a wheel over 4 cm humps and 1 cm "
        "roughness (`SegwayWheeled-v0`). J ratio = J(world) / J(step), above 1 the agent lost; Δ score = "
        "score(world) − score(step). See `docs/rigid_body.md`.",
        "",
        "| agent | J step | " + " | ".join(f"J {w} | J ratio | Δ score | falls" for w in worlds) + " |",
        "|---|---|" + "---|---|---|---|" * len(worlds),
    ]
    for r in rows:
        base = r["scenarios"]["step"]
        if base["status"] != "ok":
            continue
        cells = [_fmt(base["J"]["mean"])]
        for w in worlds:
            e = r["scenarios"][w]
            if e["status"] != "ok":
                cells += ["n/a", "", "", ""]
                continue
            ratio = e["J"]["mean"] / base["J"]["mean"] if base["J"]["mean"] else None
            delta = e["score"] - base["score"] if e["score"] is not None and base["score"] is not None else None
            cells += [_fmt(e["J"]["mean"]), _fmt(ratio), _fmt(delta), _fmt(e["fall_rate"], 2)]
        out.append(f"| {r['agent']} | " + " | ".join(cells) + " |")
    return out


def board_markdown(board: Board, plots: Sequence[str], title: str = "segway-gym leaderboard") -> str:
    """``LEADERBOARD.md``: generated tables, plots, manifest and limits."""
    doc = board.document
    man = doc["manifest"]
    rows = doc["rows"]
    scen = [s.name for s in board.scenarios]
    out = [
        f"# {title}",
        "",
        f"_Generated by `segway-leaderboard` on {man['generated_utc']} in {man['wall_time_s']:.1f} s; "
        "do not edit by hand._",
        "",
        "Score of an agent on a scenario: `J(MRAC) / J(agent)` (mean tracking cost over the same seeded episodes); "
        "overall: geometric mean over the scenarios it ran. MRAC is 1.0 by construction; higher is better. "
        "Brackets: 95 % paired bootstrap interval over episodes.",
        "",
        "## Overall",
        "",
        "| rank | agent | env | score [95 % CI] | scenarios scored |",
        "|---:|---|---|---|---:|",
    ]
    for i, r in enumerate(rows, 1):
        out.append(f"| {i} | {r['agent']} | {r['env_id']} | {_score_cell(r)} | {r['scenarios_scored']}/{len(scen)} |")
    out += ["", "## Scores per scenario", "", "| agent | " + " | ".join(scen) + " |", "|---|" + "---|" * len(scen)]
    for r in rows:
        out.append(f"| {r['agent']} | " + " | ".join(_score_cell(r["scenarios"][s]) for s in scen) + " |")
    out += [
        "",
        "## Tracking cost J per scenario",
        "",
        "Mean ± std, worst case, CVaR (mean of the worst 20 %), fall rate, over the episodes.",
        "",
        "| scenario | agent | J mean ± std | 95 % CI | worst | CVaR | falls | RMSE m | max |θ| rad | peak F N |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in scen:
        for r in rows:
            e = r["scenarios"][s]
            if e["status"] != "ok":
                out.append(f"| {s} | {r['agent']} | n/a | | | | | | | |")
                continue
            j = e["J"]
            out.append(
                f"| {s} | {r['agent']} | {_fmt(j['mean'])} ± {_fmt(j['std'], 2)} | [{_fmt(j['ci_low'])}, "
                f"{_fmt(j['ci_high'])}] | {_fmt(j['worst'])} | {_fmt(j['cvar'])} | {_fmt(e['fall_rate'], 2)} | "
                f"{_fmt(e['rmse']['mean'])} | {_fmt(e['max_tilt']['mean'])} | {_fmt(e['peak_force']['mean'])} |"
            )
    if "step" in scen:
        out += [
            "",
            "## Step response (scenario `step`, means over seeds)",
            "",
            "| agent | rise time s | overshoot % | 2 % settling s | steady-state error m | control energy N²·s |",
            "|---|---|---|---|---|---|",
        ]
        for r in rows:
            e = r["scenarios"]["step"]
            if e["status"] == "ok":
                out.append(
                    f"| {r['agent']} | {_fmt(e['rise_time']['mean'])} | {_fmt(e['overshoot']['mean'])} | "
                    f"{_fmt(e['settling_time']['mean'])} | {_fmt(e['steady_state_error']['mean'])} | "
                    f"{_fmt(e['control_energy']['mean'])} |"
                )
    if "sine" in scen:
        conds = board.scenarios[scen.index("sine")].conditions
        out += [
            "",
            "## Sinusoid tracking (scenario `sine`): amplitude ratio |x|/|r| and phase lag (deg), "
            'fitted over t ≥ 8 s ("fell": no seed of that frequency stayed up)',
            "",
            "| agent | " + " | ".join(conds) + " |",
            "|---|" + "---|" * len(conds),
        ]
        for r in rows:
            e = r["scenarios"]["sine"]
            if e["status"] == "ok":
                cells = [
                    "fell"
                    if e["conditions"][c]["amplitude_ratio"] is None
                    else f"{_fmt(e['conditions'][c]['amplitude_ratio'])} / {_fmt(e['conditions'][c]['phase_lag'])}°"
                    for c in conds
                ]
                out.append(f"| {r['agent']} | " + " | ".join(cells) + " |")
    if "mass-sweep" in scen:
        conds = board.scenarios[scen.index("mass-sweep")].conditions
        out += [
            "",
            "## Mass sweep: J per rider mass (✱ = outside the training range "
            f"{TRAINING_RANGE.low:g}–{TRAINING_RANGE.high:g} kg; F = fell)",
            "",
            "| agent | "
            + " | ".join(
                c + (" ✱" if not TRAINING_RANGE.contains(float(c.split("=")[1].split()[0])) else "") for c in conds
            )
            + " |",
            "|---|" + "---|" * len(conds),
        ]
        for r in rows:
            e = r["scenarios"]["mass-sweep"]
            if e["status"] == "ok":
                cells = [
                    _fmt(e["conditions"][c]["J"]) + (" F" if e["conditions"][c]["fall_rate"] > 0 else "") for c in conds
                ]
                out.append(f"| {r['agent']} | " + " | ".join(cells) + " |")
    out += _sim_to_sim_section(rows, scen)
    out += adaptation_markdown(rows)
    out += [
        "",
        "## Frequency analysis (linearised at the upright; margins at the plant input)",
        "",
        "‖T‖∞ of r → x and r → θ, bandwidth of r → x (−3 dB), stable gain interval (gm_lower, gm_upper), phase margin, "
        "disk margin α (skew 0) with its gain (dB) and phase (deg). The plant is open-loop unstable: the loop is "
        "stable when the Nyquist count N of L = −K P equals −(open-loop unstable poles), "
        "so gain margins come as an interval and a gain *reduction* below gm_lower destabilises it. "
        "An unstable closed loop is shown as such, not as a number.",
        "",
        "| agent | source | mass kg | stable | ‖T_x‖∞ | ‖T_θ‖∞ | bandwidth rad/s | gain interval | PM deg "
        "| disk α / dB / deg | N / P |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        f = r["frequency"]
        if not f.get("masses"):
            out.append(f"| {r['agent']} | {f.get('source') or 'n/a'} | | | | | | | | | |")
            continue
        for p in f["masses"]:
            mark = "" if p["in_training_range"] else " ✱"
            if not p["stable"]:
                out.append(f"| {r['agent']} | {f['source']} | {p['rider_mass']:g}{mark} | **unstable** | | | | | | | |")
                continue
            gi = f"({_fmt(p['gm_lower'])}, {_fmt(p['gm_upper']) if p['gm_upper'] is not None else '∞'})"
            out.append(
                f"| {r['agent']} | {f['source']} | {p['rider_mass']:g}{mark} | yes | {_fmt(p['hinf_x'])} | "
                f"{_fmt(p['hinf_theta'])} | {_fmt(p['bandwidth'])} | {gi} | {_fmt(p['phase_margin'])} | "
                f"{_fmt(p['disk_margin'])} / {_fmt(p['disk_gain_margin_db'])} / {_fmt(p['disk_phase_margin'])} | "
                f"{p['nyquist_encirclements']} / {p['open_loop_unstable_poles']}"
                + ("" if p["nyquist_consistent"] else " (numerical count disagrees with the eigenvalues)")
                + " |"
            )
    if plots:
        out += ["", "## Plots", ""]
        out += [f"![{Path(p).stem}]({p})" for p in plots]
    out += ["", "## Limits", ""]
    out += [f"- {lim}" for lim in man["limits"]]
    out += ["", "## Manifest", ""]
    out.append(f"- commit: `{man['git']['commit']}`" + (" (working tree modified)" if man["git"]["dirty"] else ""))
    out.append(f"- command: `{' '.join(man['command'] or [])}`; wall time {man['wall_time_s']:.1f} s")
    out.append(f"- machine: {man['machine']['platform']}, {man['machine']['cpu_count']} CPUs")
    out.append("- packages: " + ", ".join(f"{k} {v}" for k, v in man["packages"].items() if v))
    for env_id, e in man["envs"].items():
        out.append(
            f"- env `{env_id}` (version {e['version']}): dt {e['dt_s']} s, max force {e['max_force_N']} N, fall at "
            f"|θ| > {e['fall_angle_rad']} rad or |x| > {e['track_limit_m']} m, {e['max_episode_steps']} steps; "
            f"cost weights {e['cost_weights']}; default sensor noise {e['sensor_noise_std']}"
        )
    out.append(f"- parameters (Table 1): {man['params']}")
    out.append(
        f"- mass grid {man['mass_grid_kg']} kg; training range {man['training_range_kg']} kg; fall cost "
        f"{man['fall_cost_rate_per_s']} per s; bootstrap {man['bootstrap']}"
    )
    out += ["", "| scenario | version | episodes | seeds | description |", "|---|---|---|---|---|"]
    for s in man["scenarios"]:
        seeds = sorted({e["seed"] for e in s["episodes"]})
        out.append(
            f"| {s['name']} | {s['version']} | {len(s['episodes'])} | {seeds[0]}…{seeds[-1]} | {s['description']} |"
        )
    out.append("")
    return "\n".join(out)


def write_board(
    board: Board, out_dir: str | os.PathLike[str], *, plots: bool = True, title: str = "segway-gym leaderboard"
) -> list[Path]:
    """Write ``LEADERBOARD.md``, ``leaderboard.csv``, ``leaderboard.json`` and the plots; return the paths.

    Plots come first and the Markdown last, each file atomically, so an interrupted run leaves
    either the previous complete files or none.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    plot_names: list[str] = []
    if plots:
        from eval.plots import write_plots

        for p in write_plots(board, out):
            written.append(p)
            plot_names.append(p.name)
    written.append(write_json(out / "leaderboard.json", board.document))
    written.append(write_text(out / "leaderboard.csv", board_csv(board.document)))
    written.append(write_text(out / "LEADERBOARD.md", board_markdown(board, plot_names, title)))
    return written
