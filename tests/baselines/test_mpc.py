"""The MPC: equal to the LQR where no constraint is active, constraints kept where one is, a governed target, timed solves."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from baselines import Episode, LQRAgent, MPCAgent, rollout
from baselines.mpc import GOVERNOR_TILT
from segway_env import StepReference


def _step_from_rest(agent: MPCAgent | LQRAgent, length: float, rider_mass: float, steps: int = 1000) -> Episode:
    """A ``length`` m step from rest for a ``rider_mass`` kg rider (no noise)."""
    env = gym.make("Segway-v0", rider_mass_range=None)
    options = {"reference": StepReference(length), "initial_state": [0.0, 0.0, 0.0, 0.0], "rider_mass": rider_mass}
    return rollout(agent, env, seed=0, options=options, steps=steps)


def _hold_from(agent: MPCAgent | LQRAgent, tilt: float, steps: int = 1000) -> tuple[bool, float]:
    """Hold ``r = 0`` from an initial tilt (100 kg rider, no noise): whether the rider fell, and the largest |θ|."""
    env = gym.make("Segway-v0", rider_mass_range=None)
    options = {"reference": StepReference(0.0), "initial_state": [0.0, 0.0, tilt, 0.0]}
    ep = rollout(agent, env, seed=0, options=options, steps=steps)
    assert np.abs(ep.actions).max() <= 1.0 + 1e-9
    return ep.fell, float(np.abs(ep.states[:, 2]).max())


def test_mpc_is_the_lqr_where_no_constraint_is_active() -> None:
    mpc, lqr = MPCAgent(), LQRAgent()
    rng = np.random.default_rng(0)
    obs = rng.normal(0.0, [0.3, 0.3, 0.03, 0.1, 0.3, 0.3], size=(64, 6))
    a_mpc, state = mpc.predict(obs)
    a_lqr, _ = lqr.predict(obs)
    np.testing.assert_allclose(a_mpc, a_lqr, rtol=1e-12, atol=1e-12)
    assert mpc.qp_rows == 0 and mpc.solve_times == []  # the shortcut: no QP was needed
    n = len(mpc.block_starts) + len(mpc.tilt_samples)
    assert state is not None and [s.shape for s in state] == [(64, n), (64, n), (64,)]
    np.testing.assert_array_equal(state[2], obs[:, 4])  # every target within reach: the governor passes r
    # The terminal cost is the DARE solution, so the unconstrained plan is the LQR's.
    np.testing.assert_allclose(mpc.P, mpc.Ad.T @ mpc.P @ mpc.Ad - mpc.Ad.T @ mpc.P @ mpc.Bd @ mpc.K + mpc.Q, atol=1e-8)


def test_mpc_blocks_its_moves_over_the_horizon() -> None:
    mpc = MPCAgent(horizon=150, block=10)
    assert mpc.block_starts == (0, *range(1, 150, 10)) and mpc.tilt_samples == (*range(1, 150, 10), 150)
    # The force rows are lower triangular with a unit diagonal: each block's first force is its own move
    # plus the feedback on earlier moves, which is why the hard force limit is always feasible.
    n_w = len(mpc.block_starts)
    force_rows = mpc._constraints.toarray()[:n_w, :n_w]
    np.testing.assert_allclose(np.diag(force_rows), 1.0)
    np.testing.assert_allclose(np.triu(force_rows, 1), 0.0, atol=1e-15)


def test_mpc_keeps_the_force_limit_and_solves_by_qp_where_it_binds() -> None:
    mpc = MPCAgent(force_limit=175.0)
    obs = np.array([[0.0, 0.0, 0.1, 0.0, 0.0, 0.0], [0.0, 0.0, 0.001, 0.0, 0.0, 0.0]])
    action, _ = mpc.predict(obs)
    assert abs(float(action[0, 0])) == pytest.approx(175.0 / 500.0, rel=1e-6)  # LQR asks for more
    assert float(action[1, 0]) == pytest.approx(float(LQRAgent().predict(obs[1])[0][0]), rel=1e-12)
    assert mpc.qp_rows == 1 and len(mpc.solve_times) == 1 and mpc.fallbacks == 0


@pytest.mark.parametrize("tilt", [0.38, -0.40])
def test_mpc_keeps_the_rider_from_a_tilt_the_lqr_drops(tilt: float) -> None:
    """From 0.38 rad the saturated LQR overshoots and falls backwards; the MPC's tilt constraint brakes in time."""
    assert _hold_from(LQRAgent(), tilt, steps=300)[0]
    mpc = MPCAgent()
    fell, worst = _hold_from(mpc, tilt)
    assert not fell and worst < 0.5
    assert mpc.qp_rows > 0 and mpc.fallbacks == 0 and len(mpc.solve_times) == mpc.qp_rows
    # A QP of 16 moves and 16 slacks, warm started: milliseconds, not seconds.
    assert float(np.median(mpc.solve_times)) < 0.05


def test_mpc_counts_a_fallback_and_uses_the_clipped_lqr() -> None:
    mpc = MPCAgent(max_iter=1)  # OSQP cannot converge in one iteration, warm or cold
    obs = np.array([0.0, 0.0, 0.38, 0.0, 0.0, 0.0])
    action, _ = mpc.predict(obs)
    assert mpc.fallbacks == 1 and mpc.retries == 1 and mpc.qp_rows == 1 and len(mpc.solve_times) == 2
    assert float(action[0]) == pytest.approx(1.0)  # the LQR asks for more than the limit
    mpc.reset_stats()
    assert (mpc.fallbacks, mpc.retries, mpc.qp_rows, mpc.rows, mpc.solve_times) == (0, 0, 0, 0, [])


class _FailsFirstSolve:
    """OSQP with its first ``solve`` reported as "maximum iterations reached" (status -2)."""

    def __init__(self, solver: Any) -> None:
        self.solver, self.calls, self.warm_starts, self.settings = solver, 0, [], []

    def update(self, **kwargs: Any) -> None:
        self.solver.update(**kwargs)

    def update_settings(self, **kwargs: Any) -> None:
        self.settings.append(kwargs)
        self.solver.update_settings(**kwargs)

    def warm_start(self, *, x: np.ndarray, y: np.ndarray) -> None:
        self.warm_starts.append((x.copy(), y.copy()))
        self.solver.warm_start(x=x, y=y)

    def solve(self, raise_error: bool = False) -> Any:
        self.calls += 1
        result = self.solver.solve(raise_error=raise_error)
        return SimpleNamespace(info=SimpleNamespace(status_val=-2)) if self.calls == 1 else result


def test_mpc_retries_a_failed_warm_start_cold() -> None:
    """A failed warm-started solve is solved again from zero with the initial rho; the plan is the QP's."""
    obs = np.array([[0.0, 0.0, 0.38, 0.0, 0.0, 0.0]])
    expected, _ = MPCAgent().predict(obs)
    mpc = MPCAgent()
    flaky = _FailsFirstSolve(mpc._solver)
    mpc._solver = flaky
    fresh = mpc.initial_memory(obs[:, 0])
    warm = (np.full_like(fresh[0], 0.1), np.full_like(fresh[1], 0.1), fresh[2])
    action, _ = mpc.predict(obs, warm)
    assert (mpc.retries, mpc.fallbacks, mpc.qp_rows, len(mpc.solve_times)) == (1, 0, 1, 2)
    assert np.all(flaky.warm_starts[0][0] == 0.1) and all(np.all(v == 0.0) for v in flaky.warm_starts[1])
    assert flaky.settings == [{"rho": 0.1}]
    np.testing.assert_allclose(action, expected, atol=1e-4)  # OSQP's tolerance


def test_governed_target_keeps_the_plan_within_its_bounds() -> None:
    """From rest, a 3 m target is cut to the longest step whose LQR plan keeps the force and tilt bounds."""
    mpc = MPCAgent()
    obs = np.array([[0.0, 0.0, 0.0, 0.0, 3.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.5, 0.0]])
    _, state = mpc.predict(obs)
    assert state is not None
    far, near = state[2]
    assert 0.0 < far < 3.0 and near == 0.5  # half a metre is within reach: r itself
    e = np.array([-far, 0.0, 0.0, 0.0])
    force, tilt = np.abs(mpc._free_force @ e).max(), np.abs(mpc._free_tilt @ e).max()  # at the samples
    assert force <= 1.0 + 1e-9 and tilt <= GOVERNOR_TILT + 1e-9
    assert max(force, tilt / GOVERNOR_TILT) == pytest.approx(1.0)  # the binding bound is met, not undershot
    assert mpc.qp_rows == 0  # the governed plan needs no QP
    # A target already reached stays put, and a broken bound (a large tilt) only stops the target moving.
    _, state = mpc.predict(np.array([[0.0, 0.0, 0.38, 0.0, 0.0, 0.0], [0.0, 0.0, 0.38, 0.0, 1.0, 0.0]]))
    assert state is not None and state[2][0] == 0.0 and 0.0 <= state[2][1] < 1.0


def test_mpc_governor_keeps_a_heavy_rider_on_a_long_step() -> None:
    """3.2 m from rest at 160 kg (not a board condition): the LQR and the ungoverned MPC fall, the governed one arrives."""
    assert _step_from_rest(LQRAgent(), 3.2, 160.0, steps=400).fell
    assert _step_from_rest(MPCAgent(governor_tilt=None), 3.2, 160.0, steps=400).fell
    mpc = MPCAgent()
    ep = _step_from_rest(mpc, 3.2, 160.0)
    assert not ep.fell and abs(ep.states[-1, 0] - 3.2) < 0.05
    assert np.abs(ep.states[:, 2]).max() < 0.25 and mpc.fallbacks == 0


def test_mpc_governor_is_idle_on_a_reachable_step() -> None:
    """The 1 m step: the target is r at every period and the MPC is the LQR, action for action."""
    mpc = MPCAgent()
    ep = _step_from_rest(mpc, 1.0, 100.0, steps=600)
    lqr_actions, _ = LQRAgent().predict(ep.observations[:-1])
    np.testing.assert_allclose(ep.actions, lqr_actions[:, 0], rtol=0, atol=1e-7)  # float32 actions
    assert all(np.array_equal(m[2], [1.0]) for m in ep.memories) and mpc.qp_rows == 0


def test_mpc_warm_start_is_per_row_and_reset_at_episode_start() -> None:
    mpc = MPCAgent()
    obs = np.array([[0.0, 0.0, 0.38, 0.0, 0.0, 0.0], [0.0, 0.0, 0.01, 0.0, 0.0, 0.0]])
    _, state = mpc.predict(obs)
    assert state is not None
    assert np.any(state[0][0] != 0.0) and np.all(state[0][1] == 0.0)  # only the QP row keeps a plan
    _, state = mpc.predict(obs[[1, 1]], state, episode_start=np.array([True, False]))
    assert state is not None and np.all(state[0] == 0.0)


def test_mpc_refuses_bad_options() -> None:
    with pytest.raises(ValueError, match="horizon must be an integer >= 1"):
        MPCAgent(horizon=0)
    with pytest.raises(ValueError, match="block must be an integer >= 1"):
        MPCAgent(block=0)
    with pytest.raises(ValueError, match="max_iter must be an integer >= 1"):
        MPCAgent(max_iter=0)
    with pytest.raises(ValueError, match="tilt_limit must be finite and > 0"):
        MPCAgent(tilt_limit=-0.1)
    with pytest.raises(ValueError, match="force_limit must be finite and > 0"):
        MPCAgent(force_limit=0.0)
    with pytest.raises(ValueError, match="governor_tilt must be finite and > 0"):
        MPCAgent(governor_tilt=0.0)
