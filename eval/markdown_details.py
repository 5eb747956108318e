"""The detail sections of ``LEADERBOARD.md``: per-scenario metric tables, sim-to-sim, frequency analysis, manifest."""

from __future__ import annotations

from typing import Any

from eval.board import Board
from eval.markdown_cells import fmt
from eval.scenarios import TRAINING_RANGE

__all__ = [
    "cost_section",
    "frequency_section",
    "manifest_section",
    "mass_sweep_section",
    "sim_to_sim_section",
    "sine_section",
    "step_section",
]


def cost_section(rows: list[dict[str, Any]], scen: list[str]) -> list[str]:
    """Tracking cost ``J`` per scenario and agent: mean ± std, interval, worst case, CVaR, falls, RMSE, tilt, force."""
    out: list[str] = []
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
                f"| {s} | {r['agent']} | {fmt(j['mean'])} ± {fmt(j['std'], 2)} | [{fmt(j['ci_low'])}, "
                f"{fmt(j['ci_high'])}] | {fmt(j['worst'])} | {fmt(j['cvar'])} | {fmt(e['fall_rate'], 2)} | "
                f"{fmt(e['rmse']['mean'])} | {fmt(e['max_tilt']['mean'])} | {fmt(e['peak_force']['mean'])} |"
            )
    return out


def step_section(rows: list[dict[str, Any]], scen: list[str]) -> list[str]:
    """The step response of every agent on ``step`` (means over seeds); nothing without that scenario."""
    out: list[str] = []
    if "step" not in scen:
        return []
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
                f"| {r['agent']} | {fmt(e['rise_time']['mean'])} | {fmt(e['overshoot']['mean'])} | "
                f"{fmt(e['settling_time']['mean'])} | {fmt(e['steady_state_error']['mean'])} | "
                f"{fmt(e['control_energy']['mean'])} |"
            )
    return out


def sine_section(board: Board, rows: list[dict[str, Any]], scen: list[str]) -> list[str]:
    """Amplitude ratio and phase lag per ``sine`` frequency and agent; nothing without that scenario."""
    out: list[str] = []
    if "sine" not in scen:
        return []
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
                else f"{fmt(e['conditions'][c]['amplitude_ratio'])} / {fmt(e['conditions'][c]['phase_lag'])}°"
                for c in conds
            ]
            out.append(f"| {r['agent']} | " + " | ".join(cells) + " |")
    return out


def mass_sweep_section(board: Board, rows: list[dict[str, Any]], scen: list[str]) -> list[str]:
    """``J`` per rider mass of ``mass-sweep`` and agent, masses outside the training range marked."""
    out: list[str] = []
    if "mass-sweep" not in scen:
        return []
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
                fmt(e["conditions"][c]["J"]) + (" F" if e["conditions"][c]["fall_rate"] > 0 else "") for c in conds
            ]
            out.append(f"| {r['agent']} | " + " | ".join(cells) + " |")
    return out


def manifest_section(man: dict[str, Any]) -> list[str]:
    """The board's limits and manifest: commit, command, machine, packages, envs, parameters, scenarios."""
    out: list[str] = []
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
    return out


def sim_to_sim_section(rows: list[dict[str, Any]], scen: list[str]) -> list[str]:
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
        cells = [fmt(base["J"]["mean"])]
        for w in worlds:
            e = r["scenarios"][w]
            if e["status"] != "ok":
                cells += ["n/a", "", "", ""]
                continue
            ratio = e["J"]["mean"] / base["J"]["mean"] if base["J"]["mean"] else None
            delta = e["score"] - base["score"] if e["score"] is not None and base["score"] is not None else None
            cells += [fmt(e["J"]["mean"]), fmt(ratio), fmt(delta), fmt(e["fall_rate"], 2)]
        out.append(f"| {r['agent']} | " + " | ".join(cells) + " |")
    return out


def frequency_section(rows: list[dict[str, Any]]) -> list[str]:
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
                f"- {r['agent']}: bias {fmt(f['bias_force_N'])} N at observation 0; "
                + (f"equilibrium at x* = {fmt(x_star)} m" if x_star is not None else "no equilibrium found")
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
            gi = f"({fmt(p['gm_lower'])}, {fmt(p['gm_upper']) if p['gm_upper'] is not None else '∞'})"
            out.append(
                f"| {r['agent']} | {f['source']} | {p['rider_mass']:g}{mark} | yes | {fmt(p['hinf_x'])} | "
                f"{fmt(p['hinf_theta'])} | {fmt(p['bandwidth'])} | {fmt(p.get('tracking_bandwidth'))} / "
                f"{fmt(p.get('tracking_limit'))} | {gi} | {fmt(p['phase_margin'])} | "
                f"{fmt(p['disk_margin'])} / {fmt(p['disk_gain_margin_db'])} / {fmt(p['disk_phase_margin'])} | "
                f"{p['nyquist_encirclements']} / {p['open_loop_unstable_poles']}"
                + ("" if p["nyquist_consistent"] else " (numerical count disagrees with the eigenvalues)")
                + " |"
            )
    return out
