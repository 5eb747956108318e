"""Aggregate a sweep per agent family and write ``sweep.md``, ``sweep.json`` and ``sweep.png``.

Per family, each seed's agent gets the leaderboard's scores ``J(MRAC) / J(agent)`` per scenario
and its overall score, their geometric mean (MRAC = 1, higher is better). The family's headline is
the rliable-style interquartile mean over seeds of the overall scores (:mod:`sweep.stats`), so a
one-seed row is exactly its leaderboard score, with a 95 % bootstrap interval over seeds; beside
it the median, minimum and maximum over seeds, and per scenario the IQM over seeds. A row with one
seed (every classical agent: they are deterministic) has no interval (``None``, shown "one seed"):
a resample of one seed says nothing about the spread. The table holds no wall times, so two runs
of the same sweep (on any backend) print the same table.
"""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sweep.grid import scores_from_costs
from sweep.runner import SweepResult
from sweep.stats import BOOTSTRAP_SEED, N_BOOTSTRAP, iqm, stratified_bootstrap_ci

__all__ = ["aggregate", "markdown_table", "plot_sweep", "write_report"]


def _row(
    name: str, kind: str, matrix: list[list[float]], overall: list[float], scenarios: Sequence[str]
) -> dict[str, Any]:
    row: dict[str, Any] = {"name": name, "kind": kind, "seeds_scored": len(overall)}
    if not matrix:
        row.update(iqm=None, iqm_ci=None, median=None, min=None, max=None, per_scenario={})
        return row
    x = np.asarray(matrix, dtype=np.float64)

    def interval(values: Any) -> list[float] | None:
        return list(stratified_bootstrap_ci(values)) if len(values) >= 2 else None

    row.update(
        iqm=iqm(overall),
        iqm_ci=interval(overall),
        median=float(np.median(overall)),
        min=float(np.min(overall)),
        max=float(np.max(overall)),
        per_scenario={s: {"iqm": iqm(x[:, j]), "ci": interval(x[:, j])} for j, s in enumerate(scenarios)},
    )
    return row


def _kind(agent: str) -> str:
    """``reference`` (MRAC, the normaliser), else the board's kind of the agent (:func:`eval.registry.agent_kind`)."""
    from eval.registry import REFERENCE_AGENT, agent_kind

    return "reference" if agent == REFERENCE_AGENT else agent_kind(agent, None)


def _interval(value: float, ci: list[float] | None, digits: str = ".3f") -> str:
    return (
        f"{value:{digits}} [{ci[0]:{digits}}, {ci[1]:{digits}}]" if ci is not None else f"{value:{digits}} (one seed)"
    )


def aggregate(result: SweepResult) -> dict[str, Any]:
    """The sweep document: one row per family (with its trials) and per baseline, plus the manifest."""
    from eval.registry import REFERENCE_AGENT

    spec = result.spec
    reference = {s: result.cells[(REFERENCE_AGENT, s)].costs for s in spec.scenarios}
    families = []
    for family in spec.families:
        trials = [r for r in result.records if r.get("family_id") == family.family_id]
        done = [r for r in trials if r.get("status") == "done"]
        # Scenarios every finished seed could be scored on (a Segway-v0 agent may skip none, others n/a).
        scored = [s for s in spec.scenarios if done and all(r["evaluation"][s]["score"] is not None for r in done)]
        matrix = [[float(r["evaluation"][s]["score"]) for s in scored] for r in done] if scored else []
        overall = [math.exp(float(np.mean(np.log(row)))) for row in matrix]
        row = _row(family.name, "family", matrix, overall, scored)
        row.update(
            family=family.to_dict(),
            seeds=[r["seed"] for r in trials],
            seeds_failed=[r["seed"] for r in trials if r.get("status") != "done"],
            scenarios_scored=scored,
            trials=[
                {
                    "trial_id": r["trial_id"],
                    "seed": r["seed"],
                    "status": r.get("status"),
                    "score": r.get("score"),
                    "attempts": len(r.get("attempts", [])),
                    "error": r.get("error"),
                    "per_scenario": {s: r["evaluation"][s]["score"] for s in spec.scenarios}
                    if r.get("status") == "done"
                    else None,
                }
                for r in trials
            ],
        )
        families.append(row)
    baselines = []
    for agent in dict.fromkeys([*spec.baselines, REFERENCE_AGENT]):
        costs = {s: result.cells[(agent, s)].costs for s in spec.scenarios}
        per, overall_score = scores_from_costs(
            {k: (None if v is None else list(v)) for k, v in costs.items()},
            {k: (None if v is None else list(v)) for k, v in reference.items()},
        )
        scored = [s for s in spec.scenarios if s in per]
        matrix = [[per[s] for s in scored]] if scored else []
        row = _row(agent, _kind(agent), matrix, [overall_score] if overall_score is not None else [], scored)
        row.update(scenarios_scored=scored, score=overall_score)
        baselines.append(row)
    from train.artefacts import git_commit, package_versions

    manifest = {
        "generated_utc": dt.datetime.now(dt.timezone.utc).replace(microsecond=0).isoformat(),
        "seeds": list(spec.seeds),
        "scenarios": list(spec.scenarios),
        "episodes_per_condition": spec.episodes,
        "reference_agent": REFERENCE_AGENT,
        "score": "J(MRAC) / J(agent) per scenario (the leaderboard's); overall = geometric mean over scenarios",
        "aggregate": "interquartile mean over seeds of the overall (geometric-mean) score, 95 % bootstrap "
        "percentile interval over seeds (rliable-style; none for one seed)",
        "bootstrap": {"resamples": N_BOOTSTRAP, "seed": BOOTSTRAP_SEED},
        "trials_run": result.ran,
        "trials_skipped_as_done": result.skipped,
        "trials_failed": result.failed,
        "wall_seconds": round(result.wall_seconds, 2),
        "trials_wall_seconds": round(result.trials_wall_seconds, 2),
        "commit": git_commit(),
        "packages": package_versions(),
    }
    return {"manifest": manifest, "families": families, "baselines": baselines}


def _num(v: float | None) -> str:
    return "—" if v is None else f"{v:.3f}"


def markdown_table(document: dict[str, Any]) -> str:
    """The aggregate table (Markdown): one row per family, then the baselines."""
    lines = [
        "| agent | kind | seeds | score: IQM over seeds [95 % CI] | median | min | max | failed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in [*document["families"], *document["baselines"]]:
        cell = _interval(row["iqm"], row["iqm_ci"]) if row["iqm"] is not None else "n/a"
        seeds = len(row.get("seeds", [])) or 1
        failed = row.get("seeds_failed", [])
        lines.append(
            f"| {row['name']} | {row['kind']} | {row['seeds_scored']}/{seeds} | {cell} | {_num(row['median'])} | "
            f"{_num(row['min'])} | {_num(row['max'])} | {', '.join(f'seed {s}' for s in failed) or '—'} |"
        )
    return "\n".join(lines) + "\n"


def _per_scenario_table(document: dict[str, Any]) -> str:
    scenarios = document["manifest"]["scenarios"]
    lines = ["| agent | " + " | ".join(scenarios) + " |", "|---|" + "---|" * len(scenarios)]
    for row in [*document["families"], *document["baselines"]]:
        cells = []
        for s in scenarios:
            entry = row["per_scenario"].get(s)
            cells.append("n/a" if entry is None else _interval(entry["iqm"], entry["ci"], ".3g"))
        lines.append(f"| {row['name']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _markdown(document: dict[str, Any]) -> str:
    m = document["manifest"]
    families = "\n".join(
        f"- `{f['name']}`: {f['family']['algo']} on {f['family']['env_id']}, overrides "
        f"`{f['family']['overrides']}`; trials in `trials/{f['family']['family_id']}-seed<k>/`"
        for f in document["families"]
    )
    return (
        "# Multi-seed sweep\n\n"
        f"Generated by `segway-sweep` ({m['generated_utc']}, commit `{m['commit']}`). Seeds {m['seeds']}; "
        f"scenarios {', '.join(m['scenarios'])}; {m['episodes_per_condition'] or 'default'} episode(s) per "
        f"condition. Score = {m['score']}. Aggregate = {m['aggregate']}; {m['bootstrap']['resamples']} "
        "resamples. MRAC = 1; higher is better.\n\n"
        f"{markdown_table(document)}\n"
        "## Multi-seed leaderboard rows: score per scenario (IQM over seeds [95 % CI])\n\n"
        f"{_per_scenario_table(document)}\n"
        f"## Families\n\n{families}\n\n"
        "## Limits\n\n"
        "- Few seeds give wide intervals; families whose intervals overlap are not distinguishable.\n"
        "- Each seed is scored on the evaluator's seeded episodes (deterministic actions); the interval covers "
        "the spread over training seeds, not over episodes.\n"
        "- Classical baselines are deterministic: one seed each, so no interval; their score is the leaderboard's.\n"
        f"- Trials failed: {', '.join(m['trials_failed']) or 'none'}. "
        f"Wall time {m['wall_seconds']} s (trials {m['trials_wall_seconds']} s).\n"
    )


def plot_sweep(document: dict[str, Any], path: Path) -> Path:
    """``sweep.png``: per agent the seeds' overall scores (dots) and the IQM with its interval (bar)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from eval.atomic import atomic_path

    rows = [*document["families"], *document["baselines"]]
    fig, ax = plt.subplots(figsize=(8, 0.6 * len(rows) + 2.2))
    for y, row in enumerate(rows):
        colour = "tab:blue" if row["kind"] == "family" else "tab:grey"
        overall = [t["score"] for t in row.get("trials", []) if t["score"] is not None] or (
            [row["score"]] if row.get("score") is not None else []
        )
        ax.scatter(
            overall,
            [y] * len(overall),
            color=colour,
            alpha=0.6,
            s=25,
            zorder=3,
            label="overall score of one seed" if y == 0 else None,
        )
        if row["iqm"] is not None:
            lo, hi = row["iqm_ci"] or (row["iqm"], row["iqm"])  # one seed: the point alone
            ax.errorbar(
                row["iqm"],
                y,
                xerr=[[row["iqm"] - lo], [hi - row["iqm"]]],
                fmt="D",
                mfc="none",
                color="black",
                capsize=4,
                zorder=4,
                label="IQM, 95 % CI" if y == 0 else None,
            )
    ax.axvline(1.0, color="tab:red", linestyle="--", linewidth=1, label="MRAC = 1")
    ax.set_yticks(
        range(len(rows)), [f"{r['name']} ({r['seeds_scored']} seed{'s' * (r['seeds_scored'] != 1)})" for r in rows]
    )
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlabel("score J(MRAC) / J(agent)  (log scale, higher is better)")
    ax.set_title(
        "Multi-seed sweep: IQM over seeds × scenarios with 95 % stratified bootstrap CI (◆),\nper-seed overall scores (dots)",
        fontsize=10,
    )
    ax.grid(True, axis="x", which="both", alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=3, fontsize=8, frameon=False)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120)
    plt.close(fig)
    return path


def write_report(result: SweepResult, out: Path, plot: bool = True) -> dict[str, Any]:
    """Write ``sweep.json``, ``sweep.md`` (and ``sweep.png``) into ``out`` atomically; returns the document."""
    from eval.atomic import write_json, write_text

    document = aggregate(result)
    write_json(out / "sweep.json", document)
    write_text(out / "sweep.md", _markdown(document))
    if plot:
        plot_sweep(document, out / "sweep.png")
    return document
