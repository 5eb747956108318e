"""``LEADERBOARD.md``, from the board's document: the headline tables here, the detail sections in
:mod:`eval.markdown_details`, the cells in :mod:`eval.markdown_cells`; ``leaderboard.csv`` is :mod:`eval.board_csv`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from eval.adaptation import adaptation_markdown
from eval.board import Board
from eval.markdown_cells import agent_cell, budget_cell, chain, fmt, fresh_cell, score_cell, score_text, seed_cell
from eval.markdown_details import (
    cost_section,
    frequency_section,
    manifest_section,
    mass_sweep_section,
    sim_to_sim_section,
    sine_section,
    step_section,
)

__all__ = ["board_markdown"]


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
        f"- overall: {chain(res.get('overall', []))}",
    ]
    out += [f"- {s}: {chain(res.get(s, []))}" for s in scen]
    return out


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
        cells = [f"{score_text(r)} / {fresh_cell(r)}"]
        cells += [f"{score_text(r['scenarios'][s])} / {fresh_cell(r, s)}" for s in scen]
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
            f"{label}{' (shipped)' if label == sp['shipped'] else ''} {score_cell(v)}"
            for label, v in sp["seeds"].items()
        )
        out.append(f"| {r['agent']} | {sp['shipped']} | {seed_cell(r)} | {each} |")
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
                    f"| {agent_cell(r)} | " + " | ".join(fmt(e["conditions"][c]["score"]) for c in s.conditions) + " |"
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
            f"| {i} | {agent_cell(r)} | {r['kind']} | {r['env_id']} | {score_cell(r)} | {fresh_cell(r)} | "
            f"{seed_cell(r)} | {budget_cell(r.get('training'))} | {r['scenarios_scored']}/{len(scen)} |"
        )
    out += _versus_section(doc, scen)
    out += _fresh_section(rows, man, scen)
    out += _rare_section(doc, scen)
    out += _seeds_section(rows)
    out += ["", "## Scores per scenario", "", "| agent | " + " | ".join(scen) + " |", "|---|" + "---|" * len(scen)]
    for r in rows:
        out.append(f"| {agent_cell(r)} | " + " | ".join(score_cell(r["scenarios"][s]) for s in scen) + " |")
    out += _resolved_section(doc, scen)
    out += _conditions_section(board, rows, scen)
    out += cost_section(rows, scen)
    out += step_section(rows, scen)
    out += sine_section(board, rows, scen)
    out += mass_sweep_section(board, rows, scen)
    out += sim_to_sim_section(rows, scen)
    out += adaptation_markdown(rows)
    out += frequency_section(rows)
    if plots:
        out += ["", "## Plots", ""]
        out += [f"![{Path(p).stem}]({p})" for p in plots]
    out += manifest_section(man)
    out.append("")
    return "\n".join(out)
