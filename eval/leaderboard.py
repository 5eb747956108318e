"""The leaderboard: every agent on every scenario, scored against MRAC, written with its manifest.

:func:`run_leaderboard` evaluates agents (registered names, SB3 files or objects) on scenarios
(all agents and scenarios in one batch, :func:`eval.runner.run_batch`), runs the frequency
analysis of each agent and returns a :class:`eval.board.Board`; :func:`write_board` writes
``LEADERBOARD.md`` (:mod:`eval.markdown`), ``leaderboard.csv``, ``leaderboard.json`` and the PNG
plots (:mod:`eval.plots`) into a folder, every file atomically (:mod:`eval.atomic`). The JSON
layout is :data:`eval.schema.LEADERBOARD_SCHEMA`.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import segway_env
from eval.adaptation import adaptation_gain
from eval.atomic import write_json, write_text
from eval.board import LIMITS, AgentResult, Board, build_document, manifest
from eval.frequency import analyse_agent
from eval.markdown import board_csv, board_markdown
from eval.progress import Progress
from eval.registry import REFERENCE_AGENT, agent_env_id, agent_name, agent_names, resolve_agent
from eval.runner import run_batch
from eval.scenarios import DEFAULT_SCENARIOS, Scenario, get_scenario, scenario_with_episodes

__all__ = [
    "DEFAULT_AGENTS",
    "LIMITS",
    "AgentResult",
    "Board",
    "Progress",
    "board_csv",
    "board_markdown",
    "run_leaderboard",
    "write_board",
]

#: The classical agents (the reference agent MRAC among them) and the sanity probes.
DEFAULT_AGENTS: tuple[str, ...] = ("lqr", "lqr-ff", "mpc", "kalman-lqr", "mrac", "pid", "balance-only", "zero-force")


def _one_torch_thread() -> None:
    """Run learned policies' inference on one thread (when torch is loaded at all).

    The board calls each policy on batches of a few hundred rows, where torch's thread pool only
    adds synchronisation: on this 2-core machine under load, a SAC ``predict`` on 350 rows took
    26 ms with 2 threads and 3.3 ms with 1 (measured 2026-12-16, load average about 7).
    """
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def run_leaderboard(
    agents: Sequence[Any] | None = None,
    scenarios: Sequence[str | Scenario] = DEFAULT_SCENARIOS,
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
    """
    start = time.perf_counter()
    specs = list(agent_names() if agents is None else agents)
    if not any(s == REFERENCE_AGENT for s in specs if isinstance(s, str)):
        specs.append(REFERENCE_AGENT)
    built = [resolve_agent(s) for s in specs]
    _one_torch_thread()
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
    try:
        bar.label = f"{len(built)} agents x {len(scen)} scenarios"
        runs = run_batch(built, scen, progress=bar.update)
        for res, r, agent in zip(results, runs, built, strict=True):
            res.runs = {s.name: r[s.name] for s in scen}
            res.adaptation = adaptation_gain(agent, res.runs)
            for s in scen:
                msg = r[s.name]
                if isinstance(msg, str) and not msg.startswith("n/a: scenario") and log is not None:
                    log(f"warning: {res.name} failed on {s.name}: {msg}")
        if frequency:
            for res, agent in zip(results, built, strict=True):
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
    man = manifest(results, scen, wall, argv)
    return Board(results, scen, build_document(results, scen, man), wall)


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
