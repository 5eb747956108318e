"""The board's work for other processes: frequency analyses and Bode plots in ``spawn`` workers.

The rollouts of :func:`eval.runner.run_batch` keep one core busy; the frequency analysis of each
agent (python-control over the mass grid) and its Bode figure do not depend on one another, so
:func:`eval.leaderboard.run_leaderboard` runs the analyses in a worker while the rollouts step, and
:func:`eval.leaderboard.write_board` draws the Bode figures in workers. Workers are started with
the ``spawn`` context (no forked copy of torch's or numba's threads) and run learned policies on one
torch thread. A worker computes exactly what the calling process would: it resolves the same agent
spec and runs the same :func:`eval.frequency.analyse_agent`; results come back in submission order.
"""

from __future__ import annotations

import multiprocessing
import sys
from concurrent.futures import Executor, ProcessPoolExecutor
from typing import Any

from eval.frequency import FrequencyReport, analyse_agent
from eval.registry import resolve_agent

__all__ = ["FrequencyOutcome", "analyse", "analyse_spec", "executor", "one_torch_thread"]

#: A frequency report, or the "n/a: ..." message of the analysis that failed.
FrequencyOutcome = tuple[FrequencyReport | None, str | None]


def one_torch_thread() -> None:
    """Run learned policies' inference on one thread (when torch is loaded at all).

    The board calls each policy on batches of a few hundred rows, where torch's thread pool only
    adds synchronisation: on this 2-core machine under load, a SAC ``predict`` on 350 rows took
    26 ms with 2 threads and 3.3 ms with 1 (measured 2026-12-16, load average about 7).
    """
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def analyse(agent: Any) -> FrequencyOutcome:
    """:func:`eval.frequency.analyse_agent` of ``agent``, or the failure as ``"n/a: Type: message"``."""
    try:
        return analyse_agent(agent), None
    except Exception as exc:
        return None, f"n/a: {type(exc).__name__}: {exc}"


def analyse_spec(spec: str) -> FrequencyOutcome:
    """Resolve the agent ``spec`` (as :func:`eval.registry.resolve_agent` does) and analyse it; for workers."""
    agent = resolve_agent(spec)
    one_torch_thread()
    return analyse(agent)


def executor(workers: int) -> Executor:
    """A process pool of ``workers`` ``spawn`` workers."""
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers must be a positive int, got {workers!r}; pass 0 to the board to work serially")
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
