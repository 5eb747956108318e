"""MPC solve time: every OSQP solve of :class:`baselines.MPCAgent` (or a row built on it) on one evaluator scenario.

The MPC calls OSQP only in the rows whose predicted LQR plan would break a constraint (the LQR
elsewhere), so two figures matter: the time of one QP solve (mean, median, p95, max; setup
excluded, ``time.perf_counter`` around ``solve``, as :attr:`baselines.MPCAgent.solve_times`
records it) and the QP time amortised over every row-step the agent was asked for. The episodes
run through the evaluator itself (:func:`eval.runner.run_scenario`): the board's ``tilt`` scenario, and
:func:`large_tilt_scenario`, the tilts past the LQR's reach where the tilt constraint shapes the recovery.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from eval.scenario import Scenario

__all__ = ["LARGE_TILTS", "MPCSolveResult", "large_tilt_scenario", "measure_mpc"]

#: Initial tilts of :func:`large_tilt_scenario`, rad: past the 0.375 rad the LQR still holds (it falls backwards from 0.38).
LARGE_TILTS: tuple[float, ...] = (-0.40, -0.38, 0.38, 0.40)
#: Seed of :func:`large_tilt_scenario`'s episodes (no noise: the seed fixes nothing else), outside the board's.
LARGE_TILT_SEED = 1_000_000


@dataclass(frozen=True)
class MPCSolveResult:
    """OSQP solve times of the MPC on one scenario.

    Attributes
    ----------
    scenario : str
        ``name vN`` of the evaluator scenario that was run.
    episodes : int
        Episodes run.
    rows : int
        Row-steps the agent computed (one per episode and control period).
    qps : int
        Row-steps that needed a QP (a constraint would bind); ``len(solve_ms)`` solves were timed
        (``qps + retries``).
    fallbacks : int
        QPs whose warm-started solve and cold retry both reached neither "solved" nor "solved
        inaccurate"; the clipped LQR force was used instead.
    retries : int
        Warm-started solves that failed and were retried from a cold start.
    inaccurate : int
        Solves that ended "solved inaccurate" (used).
    falls : int
        Episodes that ended in a fall.
    solve_ms : tuple of float
        Every solve's time, ms, in call order.
    wall_s : float
        Wall time of the whole scenario run (env stepping and everything around it), s.
    """

    scenario: str
    episodes: int
    rows: int
    qps: int
    fallbacks: int
    retries: int
    inaccurate: int
    falls: int
    solve_ms: tuple[float, ...]
    wall_s: float

    def summary(self) -> dict[str, float]:
        """``mean``, ``median``, ``p95``, ``max`` ms per solve and ``per_row`` (QP ms per row-step); NaN without solves."""
        t = np.asarray(self.solve_ms, dtype=np.float64)
        if t.size == 0:
            nan = float("nan")
            return {"mean": nan, "median": nan, "p95": nan, "max": nan, "per_row": 0.0}
        return {
            "mean": float(t.mean()),
            "median": float(np.median(t)),
            "p95": float(np.percentile(t, 95)),
            "max": float(t.max()),
            "per_row": float(t.sum() / self.rows) if self.rows else float("nan"),
        }


def large_tilt_scenario() -> Scenario:
    """Hold ``r = 0`` from each of :data:`LARGE_TILTS` at the nominal 100 kg rider, one episode per tilt, 10 s."""
    from eval.scenario import NOMINAL_MASS, EpisodeSpec, Scenario
    from segway_env import StepReference

    episodes = tuple(
        EpisodeSpec(
            seed=LARGE_TILT_SEED,
            rider_mass=NOMINAL_MASS,
            reference=StepReference(0.0),
            condition=f"θ0={th:g} rad",
            initial_state=(0.0, 0.0, th, 0.0),
        )
        for th in LARGE_TILTS
    )
    return Scenario(
        "large-tilt", 1, "hold r = 0 from ±0.38, ±0.40 rad (the MPC benchmark's, not the board's)", episodes
    )


def measure_mpc(scenario: str | Scenario = "tilt", episodes: int | None = None, agent: str = "mpc") -> MPCSolveResult:
    """Run an MPC agent on an evaluator scenario and collect its solve times.

    Parameters
    ----------
    scenario : str or Scenario
        A registered scenario name (:data:`eval.scenarios.SCENARIO_NAMES`; ``tilt``, large initial
        tilts where the force limit binds, is where the MPC solves QPs on the board) or a scenario
        such as :func:`large_tilt_scenario`.
    episodes : int, optional
        Seeds per condition instead of the registered scenario's default (a smoke run); must be >= 1.
    agent : str
        A registered agent whose law is :class:`baselines.MPCAgent`: ``mpc`` (default), or a Kalman
        row that applies it to its estimate (``kalman-lqr-white``, ``kalman-lqr-ff``); the counts are
        the MPC's.
    """
    from baselines import MPCAgent
    from eval.registry import make_agent
    from eval.runner import run_scenario
    from eval.scenarios import get_scenario, scenario_with_episodes

    spec = get_scenario(scenario) if isinstance(scenario, str) else scenario
    if episodes is not None:
        spec = scenario_with_episodes(spec, episodes)
    built = make_agent(agent)
    mpc = built if isinstance(built, MPCAgent) else getattr(built, "mpc", None)
    if not isinstance(mpc, MPCAgent):
        raise ValueError(
            f"agent {agent!r} does not plan with MPCAgent; pass 'mpc', 'kalman-lqr-white' or 'kalman-lqr-ff'"
        )
    start = time.perf_counter()
    run = run_scenario(built, spec)
    wall = time.perf_counter() - start
    return MPCSolveResult(
        scenario=f"{spec.name} v{spec.version}",
        episodes=len(run.episodes),
        rows=mpc.rows,
        qps=mpc.qp_rows,
        fallbacks=mpc.fallbacks,
        retries=mpc.retries,
        inaccurate=mpc.inaccurate,
        falls=sum(bool(e.metrics["fell"]) for e in run.episodes),
        solve_ms=tuple(1e3 * t for t in mpc.solve_times),
        wall_s=wall,
    )
