"""Evaluation grids: (agent × scenario) cells scored by the shared evaluator, locally or as Ray tasks.

A cell is one agent (a registered name such as ``"mrac"`` or a ``segway-train`` run directory) on
one scenario with a given number of seeds per condition; it returns the per-episode tracking costs
``J`` of :func:`eval.runner.run_scenario`, in the scenario's episode order. Every cell is
deterministic (seeded episodes, deterministic actions): on one machine the same cell gives the same
costs in-process, in a local process pool and in a Ray task, and the scores that follow from the
costs (:func:`eval.scoring.score_agent`) are the leaderboard's. Across CPUs (and batch shapes) a
learned policy's float32 forward pass may take other torch / BLAS kernels and round differently, so
there the costs agree to a relative tolerance (1e-6 is what the tests ask), not bit for bit.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Any, Literal

__all__ = ["Cell", "CellResult", "evaluate_agent", "evaluate_cell", "evaluate_grid", "init_worker", "scores_from_costs"]

Backend = Literal["inline", "local", "ray"]


def init_worker() -> None:
    """Process-pool / Ray worker set-up: one torch thread (the cores go to parallel workers)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    try:
        import torch
    except ImportError:  # classical-only grids run without torch
        return
    torch.set_num_threads(1)


@dataclass(frozen=True)
class Cell:
    """One evaluation: ``agent`` (registered name or run directory) on ``scenario``.

    ``episodes`` overrides the scenario's seeds per condition (None: the scenario's default).
    """

    agent: str
    scenario: str
    episodes: int | None = None


@dataclass(frozen=True)
class CellResult:
    """The per-episode costs ``J`` of a cell (None where the scenario does not apply), falls and the reason."""

    cell: Cell
    costs: tuple[float, ...] | None
    falls: int
    reason: str = ""


def _scenario(name: str, episodes: int | None) -> Any:
    from eval.scenarios import get_scenario, scenario_with_episodes

    scenario = get_scenario(name)
    return scenario if episodes is None else scenario_with_episodes(scenario, episodes)


def evaluate_agent(agent: Any, cell: Cell) -> CellResult:
    """Run an already built ``agent`` on ``cell``'s scenario (what every backend calls)."""
    from eval.runner import ScenarioNotApplicable, run_scenario

    try:
        run = run_scenario(agent, _scenario(cell.scenario, cell.episodes))
    except ScenarioNotApplicable as exc:
        return CellResult(cell, None, 0, f"n/a: {exc}")
    falls = sum(bool(e.metrics["fell"]) for e in run.episodes)
    return CellResult(cell, tuple(float(c) for c in run.costs), int(falls))


def evaluate_cell(cell: Cell) -> CellResult:
    """Build ``cell.agent`` with :func:`eval.registry.resolve_agent` and evaluate it."""
    from eval.registry import resolve_agent

    init_worker()
    return evaluate_agent(resolve_agent(cell.agent), cell)


def evaluate_grid(
    agents: Sequence[str],
    scenarios: Sequence[str],
    episodes: int | None = None,
    backend: Backend = "local",
    workers: int | None = None,
) -> dict[tuple[str, str], CellResult]:
    """Evaluate every (agent, scenario) cell; results keyed by ``(agent, scenario)``.

    Parameters
    ----------
    agents : sequence of str
        Registered agent names or run directories (any spec :func:`eval.registry.resolve_agent` takes).
    scenarios : sequence of str
        Scenario names (:data:`eval.scenarios.SCENARIO_NAMES`).
    episodes : int, optional
        Seeds per condition, overriding each scenario's default.
    backend : {"inline", "local", "ray"}
        ``inline``: in this process; ``local``: a spawn process pool of ``workers`` processes;
        ``ray``: one Ray task per cell on the cluster ``ray.init`` connected to (a local
        instance if none is).
    workers : int, optional
        Pool size for ``local`` (default ``os.cpu_count()``).

    Returns
    -------
    dict
        ``{(agent, scenario): CellResult}``; the same costs on every backend.
    """
    from eval.scenarios import get_scenario

    if backend not in ("inline", "local", "ray"):
        raise ValueError(f"backend must be 'inline', 'local' or 'ray', got {backend!r}")
    for name in scenarios:
        get_scenario(name)  # a misspelt name fails here, with the evaluator's "Did you mean"
    cells = [Cell(a, s, episodes) for a in agents for s in scenarios]
    if backend == "inline" or not cells:
        results = [evaluate_cell(c) for c in cells]
    elif backend == "local":
        size = max(1, min(workers or os.cpu_count() or 1, len(cells)))
        with ProcessPoolExecutor(size, mp_context=get_context("spawn"), initializer=init_worker) as pool:
            results = list(pool.map(evaluate_cell, cells))
    else:
        ray = require_ray()
        ensure_ray()
        task = ray.remote(num_cpus=1)(evaluate_cell)
        results = ray.get([task.remote(c) for c in cells])
    return {(r.cell.agent, r.cell.scenario): r for r in results}


def scores_from_costs(
    costs: Mapping[str, Sequence[float] | None], reference: Mapping[str, Sequence[float] | None]
) -> tuple[dict[str, float], float | None]:
    """Per-scenario scores (geometric mean over conditions of ``J_c(MRAC) / J_c(agent)``) and their geometric
    mean, exactly as the leaderboard scores them."""
    import numpy as np

    from eval.scoring import score_agent

    def by_condition(name: str, values: Sequence[float] | None) -> dict[str, Any] | None:
        # The leaderboard scores each condition (frequency, mass, ...) apart: split the episodes as it does.
        if values is None:
            return None
        j = np.asarray(values, dtype=np.float64)
        conditions = _scenario(name, None).conditions
        labels = [e.condition for e in _scenario(name, len(j) // len(conditions)).episodes]
        if len(labels) != len(j):
            raise ValueError(f"scenario {name!r}: {len(j)} costs do not split over its {len(conditions)} conditions")
        return {c: j[[i for i, x in enumerate(labels) if x == c]] for c in conditions}

    as_arrays = {k: by_condition(k, v) for k, v in costs.items()}
    ref = {k: by_condition(k, v) for k, v in reference.items()}
    result = score_agent(as_arrays, ref, n_boot=1)
    per = {k: v[0] for k, v in result.per_scenario.items()}
    return per, (result.overall[0] if result.overall else None)


def require_ray() -> Any:
    """Import ``ray`` or raise an ImportError with the install command."""
    try:
        import ray
    except ImportError as exc:
        raise ImportError(
            'the ray backend needs Ray: pip install "segway-gym[ray]" (ray[tune] >= 2.9), or use --backend local'
        ) from exc
    return ray


def ensure_ray(address: str | None = None, num_cpus: int | None = None) -> None:
    """Connect to the cluster at ``address`` (or start a local instance) unless Ray is already initialised."""
    ray = require_ray()
    if ray.is_initialized():
        return
    if address is not None:
        ray.init(address=address, log_to_driver=False)
    else:
        ray.init(num_cpus=num_cpus, log_to_driver=False, include_dashboard=False)
