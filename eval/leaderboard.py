"""The leaderboard: every agent on every scenario, scored against MRAC, written with its manifest.

:func:`run_leaderboard` evaluates agents (registered names, SB3 files or objects) on scenarios
(all agents and scenarios in one batch, :func:`eval.runner.run_batch`), runs the frequency
analysis of each agent and returns a :class:`eval.board.Board`; :func:`write_board` writes
``LEADERBOARD.md`` (:mod:`eval.markdown`), ``leaderboard.csv``, ``leaderboard.json`` and the PNG
plots (:mod:`eval.plots`) into a folder, every file atomically (:mod:`eval.atomic`). The JSON
layout is :data:`eval.schema.LEADERBOARD_SCHEMA`.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import BrokenExecutor
from pathlib import Path
from typing import Any

import segway_env
from baselines.protocol import Agent
from eval.adaptation import adaptation_gain
from eval.atomic import write_json, write_text
from eval.board import LIMITS, AgentResult, Board, build_document, manifest
from eval.board_csv import board_csv
from eval.fresh import FRESH_SEED_MIN, default_fresh_episodes, draw_entropy, fresh_scenario
from eval.fresh import fresh_seeds as fresh_seeds_for
from eval.markdown import board_markdown
from eval.pool import FrequencyOutcome, analyse, analyse_spec, executor, one_torch_thread
from eval.progress import Progress
from eval.registry import REFERENCE_AGENT, agent_env_id, agent_kind, agent_name, agent_names, resolve_agent
from eval.runner import NotRun, run_batch
from eval.scenarios import DEFAULT_SCENARIOS, Scenario, get_scenario, scenario_with_episodes
from eval.seeds import seed_variants

__all__ = [
    "DEFAULT_AGENTS",
    "LIMITS",
    "AgentResult",
    "Board",
    "Progress",
    "board_csv",
    "board_markdown",
    "failures",
    "run_leaderboard",
    "write_board",
]

#: The classical agents (the reference agent MRAC among them) and the sanity probes.
DEFAULT_AGENTS: tuple[str, ...] = (
    "lqr",
    "lqr-ff",
    "mpc",
    "kalman-lqr",
    "kalman-lqr-white",
    "kalman-lqr-ff",
    "mrac",
    "pid",
    "balance-only",
    "zero-force",
)


def run_leaderboard(
    agents: Sequence[str | Agent] | None = None,
    scenarios: Sequence[str | Scenario] = DEFAULT_SCENARIOS,
    *,
    episodes: int | None = None,
    frequency: bool = True,
    progress: bool = True,
    argv: Sequence[str] | None = None,
    log: Callable[[str], None] | None = None,
    workers: int = 2,
    fresh_seeds: int | str | None = None,
    fresh_entropy: int | None = None,
) -> Board:
    """Evaluate ``agents`` on ``scenarios`` and score them against MRAC.

    Parameters
    ----------
    agents : sequence, optional
        Registered names, run directories, SB3 ``.zip`` paths, ``module:attribute`` or agent
        objects; default every registered agent (:func:`eval.registry.agent_names`). The
        reference agent (``mrac``) is added when missing, since every score needs it.
    scenarios : sequence
        Scenario names (or :class:`Scenario` objects); default :data:`eval.scenarios.DEFAULT_SCENARIOS`.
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
    workers : int
        Processes to use. 0 or 1: everything in this one. ``n >= 2``: the rollouts here while
        ``n - 1`` ``spawn`` workers (:mod:`eval.pool`) run the frequency analyses of the agents given
        by a string spec (agent objects are analysed here after the rollouts). The results are the
        same either way.
    fresh_seeds : int, "auto" or None
        Also run every scenario on fresh seeds drawn at run time (:mod:`eval.fresh`): that many
        per condition, ``"auto"`` for :func:`eval.fresh.default_fresh_episodes` of each scenario;
        ``None`` or 0: no fresh run. They run in the same batch as the published seeds.
    fresh_entropy : int, optional
        The entropy the fresh seeds are drawn from (default: drawn from the OS, recorded in the
        manifest; pass a recorded one to replay a board's fresh seeds).
    """
    _check_workers(workers)
    start = time.perf_counter()
    specs = list(agent_names() if agents is None else agents)
    if not any(s == REFERENCE_AGENT for s in specs if isinstance(s, str)):
        specs.append(REFERENCE_AGENT)
    built = [resolve_agent(s) for s in specs]
    one_torch_thread()
    names = [
        agent_name(a) if not isinstance(s, str) or s.endswith(".zip") or ":" in s else s
        for s, a in zip(specs, built, strict=True)
    ]
    if len(set(names)) != len(names):
        raise ValueError(f"agent names must be distinct, got {names}")
    scen = [s if isinstance(s, Scenario) else get_scenario(s) for s in scenarios]
    if episodes is not None:
        scen = [scenario_with_episodes(s, episodes) for s in scen]
    fresh, fresh_doc = _fresh_scenarios(scen, fresh_seeds, fresh_entropy)
    results = [
        AgentResult(
            n,
            agent_env_id(a),
            agent_kind(s, a),
            seed_label=getattr(a, "seed_label", None),
            training=getattr(a, "training_budget", None),
        )
        for n, s, a in zip(names, specs, built, strict=True)
    ]
    # Other training seeds of a multi-seed entry run on the same episodes; they are scored, not ranked.
    variants = [(i, label, v) for i, a in enumerate(built) for label, v in seed_variants(a).items()]
    total = sum(len(s.episodes) * round(s.duration / segway_env.DT) for s in scen) * (len(built) + len(variants))
    total += sum(len(s.episodes) * round(s.duration / segway_env.DT) for s in fresh) * len(built)
    bar = Progress(total, enabled=progress)
    pool = executor(workers - 1) if frequency and workers >= 2 else None
    try:
        futures = {
            i: pool.submit(analyse_spec, s) for i, s in enumerate(specs) if pool is not None and isinstance(s, str)
        }
        bar.label = f"{len(built)} agents x {len(scen)} scenarios"
        # One batch: the fresh episodes are rows beside the published ones (variants run published seeds only).
        fresh_names = {f.name for f in fresh}
        runs = run_batch(
            [*built, *(v for _, _, v in variants)],
            [*scen, *fresh],
            progress=bar.update,
            pairs=lambda i, s: i < len(built) or s.name not in fresh_names,
        )
        for (i, label, _), r in zip(variants, runs[len(built) :], strict=True):
            results[i].seed_runs[label] = {s.name: r[s.name] for s in scen}
        for res, r, agent in zip(results, runs[: len(built)], built, strict=True):
            res.runs = {s.name: r[s.name] for s in scen}
            res.fresh_runs = {s.name: r[f.name] for s, f in zip(scen, fresh, strict=True)} if fresh else {}
            res.adaptation = adaptation_gain(agent, res.runs)
            for s in scen:
                msg = r[s.name]
                if _failed(msg) and log is not None:
                    log(f"warning: {res.name} failed on {s.name}: {msg}")
        if frequency:
            for i, (res, agent) in enumerate(zip(results, built, strict=True)):
                bar.label = f"{res.name} / frequency analysis"
                bar.redraw()
                outcome: FrequencyOutcome | None = None
                if i in futures:
                    try:
                        outcome = futures[i].result()
                    except BrokenExecutor:  # a worker died (killed, out of memory): analyse here instead
                        outcome = None
                outcome = analyse(agent) if outcome is None else outcome
                res.frequency, res.frequency_error = outcome
                if res.frequency_error is not None and log is not None:
                    log(f"warning: frequency analysis of {res.name} failed: {res.frequency_error}")
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
        bar.close()
    wall = time.perf_counter() - start
    man = manifest(results, scen, wall, argv, fresh_doc)
    return Board(results, scen, build_document(results, scen, man), wall)


def _failed(outcome: object) -> bool:
    """A run that ended in an error, not one skipped as not applicable to the agent."""
    return isinstance(outcome, NotRun) and outcome.applicable


def failures(board: Board) -> list[str]:
    """``"<agent> on <scenario>: <reason>"`` for every run that failed (it shows n/a on the board)."""
    return [f"{a.name} on {s}: {msg}" for a in board.agents for s, msg in a.runs.items() if _failed(msg)]


#: Appended to a fresh scenario's name inside the batch, so its runs stay apart from the published ones.
_FRESH_TAG = " (fresh)"


def _fresh_scenarios(
    scen: list[Scenario], fresh_seeds: int | str | None, entropy: int | None
) -> tuple[list[Scenario], dict[str, Any] | None]:
    """The fresh twin of every scenario (:mod:`eval.fresh`), in ``scen``'s order, and the manifest's record."""
    if fresh_seeds is None or fresh_seeds == 0:
        return [], None
    if fresh_seeds != "auto" and (not isinstance(fresh_seeds, int) or isinstance(fresh_seeds, bool) or fresh_seeds < 0):
        raise ValueError(f"fresh_seeds must be an int >= 0, 'auto' or None, got {fresh_seeds!r}; e.g. fresh_seeds=4")
    source = "given" if entropy is not None else "os entropy (secrets.randbits(63))"
    entropy = draw_entropy() if entropy is None else entropy
    out, record = [], {}
    for s in scen:
        n = default_fresh_episodes(s) if fresh_seeds == "auto" else int(fresh_seeds)
        seeds = fresh_seeds_for(entropy, s.name, n)
        out.append(dataclasses.replace(fresh_scenario(s, seeds), name=s.name + _FRESH_TAG))
        record[s.name] = {"episodes_per_condition": n, "seeds": list(seeds)}
    return out, {"entropy": entropy, "source": source, "seed_min": FRESH_SEED_MIN, "scenarios": record}


def _check_workers(workers: int) -> None:
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 0:
        raise ValueError(f"workers must be an int >= 0 (0 or 1: one process), got {workers!r}")


def write_board(
    board: Board,
    out_dir: str | os.PathLike[str],
    *,
    plots: bool = True,
    title: str = "segway-gym leaderboard",
    workers: int = 2,
    animations: Mapping[str, bytes] | None = None,
) -> list[Path]:
    """Write ``LEADERBOARD.md``, ``leaderboard.csv``, ``leaderboard.json``, the plots and ``index.html``.

    ``index.html`` (:mod:`eval.html`) embeds the plots and ``animations`` (a GIF per agent name,
    :func:`eval.html.write_animations`).

    Plots come first and the Markdown last, each file atomically, so an interrupted run leaves
    either the previous complete files or none. With ``workers >= 2`` the per-agent Bode figures
    are drawn by that many ``spawn`` workers (:mod:`eval.pool`) while this process draws the rest.
    """
    _check_workers(workers)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    plot_names: list[str] = []
    if plots:
        from eval.plots import write_plots

        pool = executor(workers) if workers >= 2 else None
        try:
            for p in write_plots(board, out, pool):
                written.append(p)
                plot_names.append(p.name)
        finally:
            if pool is not None:
                pool.shutdown(cancel_futures=True)
    written.append(write_json(out / "leaderboard.json", board.document))
    written.append(write_text(out / "leaderboard.csv", board_csv(board.document)))
    written.append(write_text(out / "LEADERBOARD.md", board_markdown(board, plot_names, title)))
    from eval.html import board_html

    pngs = [p for p in written if p.suffix == ".png"]
    written.append(write_text(out / "index.html", board_html(board.document, pngs, animations, title)))
    return written
