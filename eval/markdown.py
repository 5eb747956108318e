"""The leaderboard's text files: ``LEADERBOARD.md`` and ``leaderboard.csv``, from the board's document."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from eval.adaptation import adaptation_markdown
from eval.board import Board
from eval.metrics import METRIC_NAMES
from eval.scenarios import TRAINING_RANGE

__all__ = ["CSV_FIELDS", "board_csv", "board_markdown"]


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


def _agent(row: dict[str, Any]) -> str:
    return f"{row['agent']} *(sanity)*" if row.get("sanity") else str(row["agent"])


def _chain(pairs: list[dict[str, Any]]) -> str:
    """``a ≻ b ≈ c``: ≻ where the paired interval of the score ratio excludes 1, ≈ where it does not."""
    if not pairs:
        return "—"
    text = str(pairs[0]["better"])
    for p in pairs:
        text += (" ≻ " if p["resolved"] else " ≈ ") + str(p["worse"])
    return text


def _resolved_section(doc: dict[str, Any], scen: list[str]) -> list[str]:
    res = doc.get("resolved", {})
    out = [
        "",
        "## Which differences are resolved",
        "",
        "Agents in score order; `a ≻ b`: the 95 % paired bootstrap interval of score(a)/score(b) lies above 1 (the "
        "difference is resolved), `a ≈ b`: it contains 1 (not resolved by these episodes). Resolved means consistent "
        "over the resampled seeds, not large: two agents whose scores print alike can be resolved.",
        "",
        f"- overall: {_chain(res.get('overall', []))}",
    ]
    out += [f"- {s}: {_chain(res.get(s, []))}" for s in scen]
    return out


def _score(entry: dict[str, Any]) -> str:
    return "n/a" if entry.get("score") is None else f"{entry['score']:.3f}"


def _fresh_cell(row: dict[str, Any], scenario: str | None = None) -> str:
    fresh = row.get("fresh")
    if fresh is None:
        return "—"
    entry = fresh if scenario is None else fresh["scenarios"].get(scenario)
    return "n/a" if entry is None else _score_cell(entry)


def _versus_section(doc: dict[str, Any], scen: list[str]) -> list[str]:
    """The best learned row against the best classical row, overall and per scenario (:mod:`eval.versus`)."""
    versus = doc.get("learned_vs_classical", {})
    if not versus:
        return []

    def line(key: str) -> str:
        v = versus[key]
        verdict = "resolved" if v["resolved"] else "not resolved"
        lo, hi = v["ratio_ci"]
        return f"{v['learned']} / {v['classical']} = {v['ratio']:.3f} [{lo:.2f}, {hi:.2f}] ({verdict})"

    out = [
        "",
        "## Best learned vs best classical",
        "",
        "The best `learned` row against the best `classical` row on each key (they may be different agents on "
        "different keys): score ratio with its 95 % paired bootstrap interval; above 1 the learned row is better.",
        "",
    ]
    out += [f"- {key}: {line(key)}" for key in ("overall", *scen) if key in versus]
    return out


def _fresh_section(rows: list[dict[str, Any]], man: dict[str, Any], scen: list[str]) -> list[str]:
    """Every row's scores on the fresh seeds (:mod:`eval.fresh`) beside its published ones."""
    fresh = man.get("fresh_seeds")
    if not fresh:
        return []
    counts = ", ".join(
        f"{s} {fresh['scenarios'][s]['episodes_per_condition']}" for s in scen if s in fresh["scenarios"]
    )
    out = [
        "",
        "## Fresh seeds: every scenario again on seeds drawn at run time",
        "",
        f"Seeds drawn from entropy {fresh['entropy']} ({fresh['source']}), all ≥ {fresh['seed_min']}: disjoint from "
        "the published seeds and from the tuning seeds (≥ 1 000 000). Seeds per condition: "
        f"{counts}. A row tuned to the published seeds scores well there and less here. Each cell: "
        "published score / fresh score [fresh 95 % CI].",
        "",
        "| agent | kind | overall | " + " | ".join(scen) + " |",
        "|---|---|---|" + "---|" * len(scen),
    ]
    for r in rows:
        cells = [f"{_score(r)} / {_fresh_cell(r)}"]
        cells += [f"{_score(r['scenarios'][s])} / {_fresh_cell(r, s)}" for s in scen]
        out.append(f"| {r['agent']} | {r['kind']} | " + " | ".join(cells) + " |")
    return out


def _rare_section(doc: dict[str, Any], scen: list[str]) -> list[str]:
    """The rare-event rule (:mod:`eval.rare`) and, per scenario, the seeds that hold it."""
    rare = doc.get("rare_events")
    if not rare or not rare["scenarios"]:
        return []
    bound = rare["bound"]
    out = [
        "",
        "## Rare events: enough seeds for the normaliser",
        "",
        f"Rule: every scenario has enough seeds that the 95 % interval of the normaliser's (MRAC's) scenario cost "
        f"(geometric mean over conditions of its mean J, seeds resampled as for the scores) lies within ±{bound:.0%}, "
        "on the published seeds and on the fresh ones (their half-width projected to the published count, "
        "h·√(n_fresh/n_published)), so no score is a lottery of a few falls or pushes.",
        "",
        "| scenario | seeds per condition | episodes | MRAC falls | half-width | fresh: seeds, falls, half-width "
        "→ projected | holds |",
        "|---|---:|---:|---:|---:|---|---|",
    ]
    for s in scen:
        e = rare["scenarios"].get(s)
        if e is None:
            continue
        pub, f = e["published"], e.get("fresh")
        fresh = (
            "—"
            if f is None
            else f"{f['episodes_per_condition']}, {f['fall_rate']:.0%}, ±{f['half_width']:.1%} → "
            f"±{f['projected_half_width']:.1%}"
        )
        out.append(
            f"| {s} | {pub['episodes_per_condition']} | {pub['episodes']} | {pub['fall_rate']:.0%} | "
            f"±{pub['half_width']:.1%} | {fresh} | {'yes' if e['holds'] else '**no**'} |"
        )
    return out


def _seed_cell(row: dict[str, Any]) -> str:
    spread = row.get("seeds")
    if spread is None:
        return "—"
    lo, hi = spread["iqm_ci"]
    low, high = spread["range"]
    return f"{spread['n_seeds']} seeds: {low:.3f}–{high:.3f}; IQM {spread['iqm']:.3f} [{lo:.2f}, {hi:.2f}]"


def _budget_cell(budget: dict[str, float] | None) -> str:
    """``"1.0e6 steps, 12.5 CPU-min"`` of a learned row's ``training`` (``"—"`` for an untrained agent).

    >>> _budget_cell({"env_steps": 1e6, "cpu_minutes": 12.54, "steps_per_second": 1329.0})
    '1.0e6 steps, 12.5 CPU-min'
    """
    if not budget:
        return "—"
    text = f"{budget['env_steps']:.1e} steps".replace("e+0", "e")
    return text + (f", {budget['cpu_minutes']:.1f} CPU-min" if "cpu_minutes" in budget else "")


def _seeds_section(rows: list[dict[str, Any]]) -> list[str]:
    multi = [r for r in rows if r.get("seeds")]
    if not multi:
        return []
    out = [
        "",
        "## Spread over training seeds",
        "",
        "A multi-seed zoo recipe ships one seed (the median by its validation score, never by this board) and the "
        "board runs the others on the same episodes. Range: the seeds' overall scores (geometric means, as every "
        "row's). IQM: interquartile mean of the (seed, scenario) scores with a 95 % stratified bootstrap over seeds "
        "(Agarwal et al. 2021); it drops the top and bottom quarter of those scores, so it reads the typical "
        "scenario and sits below the geometric mean where a few scenarios score far above 1.",
        "",
        "| recipe | shipped | seeds: range of overall scores; IQM [95 % CI] | every seed's overall score [95 % CI] |",
        "|---|---|---|---|",
    ]
    for r in multi:
        sp = r["seeds"]
        each = ", ".join(
            f"{label}{' (shipped)' if label == sp['shipped'] else ''} {_score_cell(v)}"
            for label, v in sp["seeds"].items()
        )
        out.append(f"| {r['agent']} | {sp['shipped']} | {_seed_cell(r)} | {each} |")
    return out


def _conditions_section(board: Board, rows: list[dict[str, Any]], scen: list[str]) -> list[str]:
    """Per-condition cost ratios of the scenarios with more than one condition (what each score is made of)."""
    out: list[str] = []
    for s in board.scenarios:
        if s.name not in scen or len(s.conditions) < 2 or s.name == "mass-sweep":
            continue
        out += [
            "",
            f"### `{s.name}` per condition: J_c(MRAC) / J_c(agent)",
            "",
            "| agent | " + " | ".join(s.conditions) + " |",
            "|---|" + "---|" * len(s.conditions),
        ]
        for r in rows:
            e = r["scenarios"][s.name]
            if e["status"] == "ok":
                out.append(
                    f"| {_agent(r)} | " + " | ".join(_fmt(e["conditions"][c]["score"]) for c in s.conditions) + " |"
                )
    return out


def _score_cell(entry: dict[str, Any]) -> str:
    if entry.get("score") is None:
        return "n/a"
    lo, hi = entry["score_ci"]
    return f"{entry['score']:.3f} [{lo:.2f}, {hi:.2f}]"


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


def _sim_to_sim_section(rows: list[dict[str, Any]], scen: list[str]) -> list[str]:
    """Sim-to-sim: each agent's ``step`` (Lagrangian) against ``rigid-body`` and ``rough-terrain``."""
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


def _frequency_section(rows: list[dict[str, Any]]) -> list[str]:
    """The frequency-analysis section; one line saying so when the run skipped it (``--no-frequency``)."""
    if not any(r["frequency"].get("source") or r["frequency"].get("masses") for r in rows):
        return ["", "## Frequency analysis", "", "Not run for this board (`--no-frequency`).", ""]
    out = [
        "",
        "## Frequency analysis (sampled-data: ZOH at the control period; margins at the plant input)",
        "",
        "Every controller is analysed as the discrete system it runs as, at dt with the plant discretised by "
        "zero-order hold; learned policies are linearised at their own equilibrium (bias = force at observation 0, "
        "x* = cart offset where the policy commands zero force). ‖T‖∞ of r → x and r → θ; |T| bandwidth of r → x "
        "(−3 dB); tracking bandwidth: first frequency where |1 − T_x| reaches 1/√2, tracking limit: where it "
        "reaches 1 (above it ignoring r beats following it); stable gain interval (gm_lower, gm_upper), phase "
        "margin, disk margin α (skew 0) with its gain (dB) and phase (deg). The plant is open-loop unstable: the "
        "loop is stable when the Nyquist count N of L = −K P equals −(open-loop unstable poles), so gain margins "
        "come as an interval and a gain *reduction* below gm_lower destabilises it. An unstable closed loop is shown "
        "as such, not as a number.",
        "",
    ]
    for r in rows:
        f = r["frequency"]
        if f.get("bias_force_N") is not None:
            x_star = f.get("equilibrium_offset_m")
            out.append(
                f"- {r['agent']}: bias {_fmt(f['bias_force_N'])} N at observation 0; "
                + (f"equilibrium at x* = {_fmt(x_star)} m" if x_star is not None else "no equilibrium found")
            )
    out += [
        "",
        "| agent | source | mass kg | stable | ‖T_x‖∞ | ‖T_θ‖∞ | \\|T\\| bw rad/s | tracking bw / limit rad/s "
        "| gain interval | PM deg | disk α / dB / deg | N / P |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        f = r["frequency"]
        if not f.get("masses"):
            out.append(f"| {r['agent']} | {f.get('source') or 'n/a'} | | | | | | | | | | |")
            continue
        for p in f["masses"]:
            mark = "" if p["in_training_range"] else " ✱"
            if not p["stable"]:
                out.append(
                    f"| {r['agent']} | {f['source']} | {p['rider_mass']:g}{mark} | **unstable** | | | | | | | | |"
                )
                continue
            gi = f"({_fmt(p['gm_lower'])}, {_fmt(p['gm_upper']) if p['gm_upper'] is not None else '∞'})"
            out.append(
                f"| {r['agent']} | {f['source']} | {p['rider_mass']:g}{mark} | yes | {_fmt(p['hinf_x'])} | "
                f"{_fmt(p['hinf_theta'])} | {_fmt(p['bandwidth'])} | {_fmt(p.get('tracking_bandwidth'))} / "
                f"{_fmt(p.get('tracking_limit'))} | {gi} | {_fmt(p['phase_margin'])} | "
                f"{_fmt(p['disk_margin'])} / {_fmt(p['disk_gain_margin_db'])} / {_fmt(p['disk_phase_margin'])} | "
                f"{p['nyquist_encirclements']} / {p['open_loop_unstable_poles']}"
                + ("" if p["nyquist_consistent"] else " (numerical count disagrees with the eigenvalues)")
                + " |"
            )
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
        "Score of an agent on a scenario: the geometric mean over the scenario's conditions (one sine frequency, "
        "one rider mass, one pulse amplitude, ...) of `J_c(MRAC) / J_c(agent)`, the ratio of mean tracking costs "
        "over the same seeded episodes of condition c; overall: geometric mean over the scenarios it ran. MRAC is "
        "1.0 by construction; higher is better. Brackets: 95 % paired bootstrap interval (seeds resampled jointly "
        "over a scenario's conditions, the same resamples for every agent). Kind: `classical` (a designed control "
        "law), `learned` (trained from data), `hybrid` (learned on top of a classical law), `sanity` (a probe, not a "
        "contender: `balance-only` balances with the LQR's gain and ignores the reference, `zero-force` does "
        "nothing and falls). Fresh seeds: the same scenarios on seeds drawn at run time (section below).",
        "",
        "## Overall",
        "",
        "| rank | agent | kind | env | score [95 % CI] | fresh seeds [95 % CI] | over training seeds: range; IQM "
        "[95 % CI] | training budget | scenarios scored |",
        "|---:|---|---|---|---|---|---|---|---:|",
    ]
    for i, r in enumerate(rows, 1):
        out.append(
            f"| {i} | {_agent(r)} | {r['kind']} | {r['env_id']} | {_score_cell(r)} | {_fresh_cell(r)} | "
            f"{_seed_cell(r)} | {_budget_cell(r.get('training'))} | {r['scenarios_scored']}/{len(scen)} |"
        )
    out += _versus_section(doc, scen)
    out += _fresh_section(rows, man, scen)
    out += _rare_section(doc, scen)
    out += _seeds_section(rows)
    out += ["", "## Scores per scenario", "", "| agent | " + " | ".join(scen) + " |", "|---|" + "---|" * len(scen)]
    for r in rows:
        out.append(f"| {_agent(r)} | " + " | ".join(_score_cell(r["scenarios"][s]) for s in scen) + " |")
    out += _resolved_section(doc, scen)
    out += _conditions_section(board, rows, scen)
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
            'fitted over t ≥ 8 s, i.e. 0.5-1 period ("fell": no seed of that frequency stayed up)',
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
    out += _frequency_section(rows)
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
