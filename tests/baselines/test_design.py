"""The designs: python-control's answers, closed-loop poles of ``as_statespace``, and refusals of bad input."""

from __future__ import annotations

from typing import Any

import control
import numpy as np
import pytest

from baselines import LQRAgent, MRACAgent, ObserverLQRAgent, PIDAgent, closed_loop
from segway_env import CostWeights, SegwayParams
from segway_env.dynamics import OUTPUT_MATRIX, linearize


def _sorted(p: Any) -> np.ndarray:
    p = np.asarray(p, dtype=complex)
    return p[np.lexsort((p.imag, p.real))]


def test_lqr_is_dlqr_on_the_exact_zoh_model() -> None:
    agent = LQRAgent()
    A, B = linearize(SegwayParams())
    sysd = control.c2d(control.ss(A, B, np.eye(4), 0), 0.01, "zoh")
    w = CostWeights()
    K, _, _ = control.dlqr(sysd.A, sysd.B, w.state_matrix, w.input_matrix(500.0))
    np.testing.assert_allclose(agent.K, K, rtol=1e-10)
    # Not the continuous gain: the hold changes the position gain by several per cent.
    Kc, _, _ = control.lqr(A, B, w.state_matrix, w.input_matrix(500.0))
    assert abs(agent.K[0, 0] - Kc[0, 0]) > 0.05 * abs(Kc[0, 0])
    assert np.all(np.abs(agent.poles) < 1.0)


def test_lqr_feed_forward_is_paper_eq59_precompensator() -> None:
    """x is a pure integrator at the upright, so K_r = −1/(C(A−BK)⁻¹B) equals the position gain."""
    agent = LQRAgent()
    assert agent.reference_gain == pytest.approx(agent.K[0, 0], rel=1e-9)
    # The same identity for the continuous design of the MRAC reference model:
    mrac = MRACAgent()
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    kr = -1.0 / (C @ np.linalg.solve(mrac.A - mrac.B @ mrac.K, mrac.B))[0, 0]
    assert kr == pytest.approx(mrac.kr0, rel=1e-9)


def test_lqr_gain_follows_the_weights() -> None:
    heavy_effort = LQRAgent(weights=CostWeights(effort=40.0))
    assert np.linalg.norm(heavy_effort.K) < np.linalg.norm(LQRAgent().K)
    explicit = LQRAgent(Q=np.diag([1.0, 0.1, 1.0, 0.1]), R=[[4.0 / 500.0**2]])
    np.testing.assert_allclose(explicit.K, LQRAgent().K)


@pytest.mark.parametrize("cls", [LQRAgent, ObserverLQRAgent, MRACAgent, PIDAgent], ids=lambda c: c.__name__)
def test_statespace_closed_loop_has_the_design_poles(cls: type) -> None:
    agent = cls()
    ctrl = agent.as_statespace()
    assert list(ctrl.input_labels) == list(agent.obs_names)
    assert list(ctrl.output_labels) == ["a"]
    assert (ctrl.dt == 0) == (cls is MRACAgent), "only MRAC is a continuous design"
    if ctrl.dt:
        assert ctrl.dt == pytest.approx(agent.dt)
    cl = closed_loop(agent)
    np.testing.assert_allclose(_sorted(cl.poles()), _sorted(agent.poles), atol=1e-8)


def test_mrac_statespace_is_the_reference_model() -> None:
    agent = MRACAgent()
    cl = closed_loop(agent)
    np.testing.assert_allclose(_sorted(cl.poles()), _sorted(np.linalg.eigvals(agent.Am)), atol=1e-9)
    # Reference model: A_m = A − BK Hurwitz and P solves the Lyapunov equation of Eqs. 54–55.
    np.testing.assert_allclose(agent.Am.T @ agent.P + agent.P @ agent.Am, -np.eye(4), atol=1e-8)
    assert np.all(np.linalg.eigvalsh(agent.P) > 0)


def test_observer_separation_principle() -> None:
    agent = ObserverLQRAgent()
    est = np.linalg.eigvals(agent.Ad - agent.L @ OUTPUT_MATRIX)
    np.testing.assert_allclose(_sorted(est), _sorted(agent.estimator_poles), atol=1e-10)
    np.testing.assert_allclose(agent.L, agent.Ad @ agent.M, atol=1e-10)
    np.testing.assert_allclose(agent.K, LQRAgent().K)
    cl = closed_loop(agent)
    np.testing.assert_allclose(_sorted(cl.poles()), _sorted(np.concatenate([LQRAgent().poles, est])), atol=1e-8)


def test_statespace_matches_predict_in_the_linear_regime(agent: Any) -> None:
    """Run the controller's state space and the agent side by side on the same small inputs."""
    ctrl = agent.as_statespace()
    rng = np.random.default_rng(0)
    obs = rng.normal(0.0, 1e-3, size=(40, agent.obs_dim))
    frozen = not ctrl.dt  # MRAC: its frozen-gain view holds at the first step of an episode (e = 0)
    z = np.zeros(ctrl.nstates)
    state = None
    starts = np.array([True])
    if ctrl.nstates and agent.env_id == "SegwayMeasured-v0":
        z = np.array([obs[0, 0], 0.0, obs[0, 1], 0.0])  # the observer's fresh-episode estimate
    for o in obs:
        expected = (ctrl.C @ z + ctrl.D @ o).item() if ctrl.nstates else (ctrl.D @ o).item()
        action, state = agent.predict(o[None, :], state=state, episode_start=starts)
        starts = np.array([frozen])
        assert float(action[0, 0]) == pytest.approx(expected, rel=1e-6, abs=1e-12)
        if ctrl.nstates:
            z = ctrl.A @ z + ctrl.B @ o


# ---------------------------------------------------------------------------------------------- refusals
@pytest.mark.parametrize("cls", [LQRAgent, ObserverLQRAgent, MRACAgent, PIDAgent], ids=lambda c: c.__name__)
def test_common_arguments_are_checked(cls: type) -> None:
    with pytest.raises(ValueError, match="max_force must be finite and > 0"):
        cls(max_force=-1.0)
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        cls(dt=float("nan"))
    with pytest.raises(TypeError, match=r"params must be a segway_env\.SegwayParams"):
        cls(params={"m": 80.0})
    with pytest.raises(TypeError, match="unexpected keyword"):
        cls(rider_mass=80.0)


def test_lqr_refuses_malformed_weights() -> None:
    with pytest.raises(ValueError, match=r"Q must have shape \(4, 4\)"):
        LQRAgent(Q=np.eye(3))
    with pytest.raises(ValueError, match="Q must be positive semidefinite"):
        LQRAgent(Q=np.diag([1.0, -1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="Q must be symmetric"):
        LQRAgent(Q=np.eye(4) + np.triu(np.ones((4, 4)), 1))
    with pytest.raises(ValueError, match="R must be positive definite"):
        LQRAgent(R=[[0.0]])
    with pytest.raises(ValueError, match="R must be finite"):
        LQRAgent(R=[[np.inf]])
    with pytest.raises(TypeError, match=r"weights must be a segway_env\.CostWeights"):
        LQRAgent(weights={"position": 1.0})


def test_observer_refuses_bad_noise() -> None:
    with pytest.raises(ValueError, match="noise_std must be two finite stds > 0"):
        ObserverLQRAgent(noise_std=(0.005, 0.0))
    with pytest.raises(ValueError, match="noise_std must be two finite stds > 0"):
        ObserverLQRAgent(noise_std=(0.005,))
    with pytest.raises(ValueError, match="process_noise_std must be finite and > 0"):
        ObserverLQRAgent(process_noise_std=0.0)
    with pytest.raises(ValueError, match="force_limit must be finite and > 0"):
        ObserverLQRAgent(force_limit=0.0)


def test_mrac_refuses_bad_options() -> None:
    with pytest.raises(ValueError, match="modification must be one of"):
        MRACAgent(modification="leakage")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="gamma_x must be finite and > 0"):
        MRACAgent(gamma_x=0.0)
    with pytest.raises(ValueError, match="lyapunov_Q must be positive definite"):
        MRACAgent(lyapunov_Q=np.diag([1.0, 1.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="hidden_units must be an integer >= 0"):
        MRACAgent(hidden_units=-2)
    with pytest.raises(ValueError, match="sigma must be finite and >= 0"):
        MRACAgent(sigma=-0.1)
    with pytest.raises(ValueError, match="force_limit must be finite and > 0"):
        MRACAgent(force_limit=-5.0)


def test_unstable_designs_are_refused() -> None:
    # An angle loop weaker than gravity (kp_theta < (M+m) g / l-ish) cannot hold the rider up.
    with pytest.raises(ValueError, match=r"PIDAgent: the nominal closed loop is not stable.*\|z\| < 1"):
        PIDAgent(kp_theta=500.0)
    # Positive feedback on the lean rate: unstable.
    with pytest.raises(ValueError, match="PIDAgent: the nominal closed loop is not stable"):
        PIDAgent(kd_x=2.0)
    with pytest.raises(ValueError, match="kp_theta must be finite and > 0"):
        PIDAgent(kp_theta=0.0)
