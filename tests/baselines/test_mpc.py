"""The MPC: equal to the LQR where no constraint is active, constraints kept where one is, timed solves."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from baselines import LQRAgent, MPCAgent, rollout


def test_mpc_is_the_lqr_where_no_constraint_is_active() -> None:
    mpc, lqr = MPCAgent(), LQRAgent()
    rng = np.random.default_rng(0)
    obs = rng.normal(0.0, [0.3, 0.3, 0.03, 0.1, 0.3, 0.3], size=(64, 6))
    a_mpc, state = mpc.predict(obs)
    a_lqr, _ = lqr.predict(obs)
    np.testing.assert_allclose(a_mpc, a_lqr, rtol=1e-12, atol=1e-12)
    assert mpc.qp_rows == 0 and mpc.solve_times == []  # the shortcut: no QP was needed
    assert state is not None and state[0].shape == (64, 6 * mpc.horizon)
    # The terminal cost is the DARE solution, so the unconstrained plan is the LQR's.
    np.testing.assert_allclose(mpc.P, mpc.Ad.T @ mpc.P @ mpc.Ad - mpc.Ad.T @ mpc.P @ mpc.Bd @ mpc.K + mpc.Q, atol=1e-8)


def test_mpc_keeps_the_force_limit_and_solves_by_qp_where_it_binds() -> None:
    mpc = MPCAgent(force_limit=175.0)
    obs = np.array([[0.0, 0.0, 0.3, 0.0, 0.0, 0.0], [0.0, 0.0, 0.001, 0.0, 0.0, 0.0]])
    action, _ = mpc.predict(obs)
    assert abs(float(action[0, 0])) == pytest.approx(175.0 / 500.0, rel=1e-6)  # LQR asks for more
    assert float(action[1, 0]) == pytest.approx(float(LQRAgent().predict(obs[1])[0][0]), rel=1e-12)
    assert mpc.qp_rows == 1 and len(mpc.solve_times) == 1 and mpc.fallbacks == 0


def test_mpc_recovers_a_large_tilt_within_its_limits() -> None:
    """From 0.35 rad the LQR saturates the actuator; the MPC plans within it and keeps the rider up."""
    env = gym.make("Segway-v0", rider_mass_range=None)
    mpc = MPCAgent()
    ep = rollout(mpc, env, seed=0, options={"reference": "step", "initial_state": [0.0, 0.0, 0.35, 0.0]}, steps=500)
    assert not ep.fell
    assert np.abs(ep.actions).max() <= 1.0 + 1e-9
    assert mpc.qp_rows > 0 and mpc.fallbacks == 0
    # A QP with 300 variables, warm started: milliseconds, not seconds (measured ~2 ms under load).
    assert float(np.median(mpc.solve_times)) < 0.05


def test_mpc_refuses_bad_options() -> None:
    with pytest.raises(ValueError, match="horizon must be an integer >= 1"):
        MPCAgent(horizon=0)
    with pytest.raises(ValueError, match="tilt_limit must be finite and > 0"):
        MPCAgent(tilt_limit=-0.1)
    with pytest.raises(ValueError, match="force_limit must be finite and > 0"):
        MPCAgent(force_limit=0.0)
