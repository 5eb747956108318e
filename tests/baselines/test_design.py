"""The designs: python-control's answers, closed-loop poles of ``as_statespace``, and refusals of bad input."""

from __future__ import annotations

from typing import Any

import control
import numpy as np
import pytest

from baselines import LQRAgent, LQRFeedForwardAgent, MPCAgent, MRACAgent, ObserverLQRAgent, PIDAgent, closed_loop
from baselines.observer import disturbance_inputs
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


def test_lqr_reference_gain_is_paper_eq59_precompensator() -> None:
    """x is a pure integrator at the upright, so K_r = 1/(C(I−Ad+BdK)⁻¹Bd) equals the position gain."""
    agent = LQRAgent()
    assert agent.reference_gain == pytest.approx(agent.K[0, 0], rel=1e-9)
    D = agent.as_statespace().D[0] * agent.max_force
    np.testing.assert_allclose(D, [*(-agent.K[0]), agent.K_r, 0.0], rtol=1e-12)  # u = −K s + K_r r, no ṙ
    ff = LQRFeedForwardAgent().as_statespace().D[0] * agent.max_force
    assert ff[5] == pytest.approx(agent.K[0, 1], rel=1e-12)  # lqr-ff feeds ṙ forward with the velocity gain


def _amplitude_ratio(agent: Any, omegas: np.ndarray) -> np.ndarray:
    """|x / r| for r = sin(ωt) (ṙ = ω cos(ωt), so the ṙ path adds jω times its transfer)."""
    cl = closed_loop(agent)
    z = np.exp(1j * omegas * agent.dt)
    t_r = np.asarray(cl[["x"], ["r"]](z)).reshape(-1)
    t_rdot = np.asarray(cl[["x"], ["r_dot"]](z)).reshape(-1)
    return np.abs(t_r + 1j * omegas * t_rdot)


def test_lqr_never_amplifies_a_sinusoid_and_lqr_ff_does() -> None:
    """The done-when of the Eq. 59 change: |T_rx| <= 1.05 at every frequency (sampled-data, ZOH)."""
    omegas = np.geomspace(0.01, 0.99 * np.pi / 0.01, 2000)
    assert _amplitude_ratio(LQRAgent(), omegas).max() <= 1.05
    at = np.array([0.5, 1.0, 2.0, 4.0])
    np.testing.assert_allclose(_amplitude_ratio(LQRAgent(), at), [0.98, 0.89, 0.61, 0.34], atol=0.01)
    np.testing.assert_allclose(_amplitude_ratio(LQRFeedForwardAgent(), at), [1.22, 1.58, 1.88, 2.02], atol=0.01)


def test_mrac_shares_the_lqr_design_basis() -> None:
    lqr, mrac = LQRAgent(), MRACAgent()
    np.testing.assert_array_equal(mrac.K, lqr.K)
    assert mrac.kr0 == lqr.K_r
    np.testing.assert_allclose(_sorted(mrac.poles), _sorted(lqr.poles), atol=1e-12)


def test_lqr_gain_follows_the_weights() -> None:
    heavy_effort = LQRAgent(weights=CostWeights(effort=40.0))
    assert np.linalg.norm(heavy_effort.K) < np.linalg.norm(LQRAgent().K)
    explicit = LQRAgent(Q=np.diag([1.0, 0.1, 1.0, 0.1]), R=[[4.0 / 500.0**2]])
    np.testing.assert_allclose(explicit.K, LQRAgent().K)


ALL = [LQRAgent, LQRFeedForwardAgent, MPCAgent, ObserverLQRAgent, MRACAgent, PIDAgent]


@pytest.mark.parametrize("cls", ALL, ids=lambda c: c.__name__)
def test_statespace_closed_loop_has_the_design_poles(cls: type) -> None:
    agent = cls()
    ctrl = agent.as_statespace()
    assert list(ctrl.input_labels) == list(agent.obs_names)
    assert list(ctrl.output_labels) == ["a"]
    assert ctrl.dt == pytest.approx(agent.dt), "every agent is a sampled-data design at the control period"
    cl = closed_loop(agent)
    np.testing.assert_allclose(_sorted(cl.poles()), _sorted(agent.poles), atol=1e-8)


def test_mrac_statespace_is_the_reference_model() -> None:
    agent = MRACAgent()
    cl = closed_loop(agent)
    np.testing.assert_allclose(_sorted(cl.poles()), _sorted(np.linalg.eigvals(agent._Amd)), atol=1e-9)
    # P solves the Lyapunov equation of Eqs. 54–55 with Q_L = Q + Kᵀ R K of the cost weights: eᵀ P e is the
    # cost-to-go of the LQR policy, and P B is (nearly) the LQR gain direction R K (exactly for the continuous K).
    w = CostWeights()
    R = w.effort / agent.max_force**2
    Q_L = w.state_matrix + R * agent.K.T @ agent.K
    np.testing.assert_allclose(agent.lyapunov_Q, Q_L, rtol=1e-12)
    np.testing.assert_allclose(agent.Am.T @ agent.P + agent.P @ agent.Am, -Q_L, atol=1e-8)
    assert np.all(np.linalg.eigvalsh(agent.P) > 0)
    ratio = agent._PB / (R * agent.K[0])
    np.testing.assert_allclose(ratio, 1.09, atol=0.025)  # measured 1.11 / 1.11 / 1.07 / 1.09
    # The cost weights alone (the previous Q_L) tilt the adaptation away from the θ channel: 0.61 / 0.48 / 0.22 / 0.36.
    old = MRACAgent(lyapunov_Q=w.state_matrix)
    np.testing.assert_allclose(old._PB / (R * agent.K[0]), [0.61, 0.48, 0.22, 0.36], atol=0.01)
    # Per-channel rates Γ_i = γ F² / d_i²: the θ channel 100× the x channel.
    assert agent.rates[2] == pytest.approx(100.0 * agent.rates[0])
    table2 = MRACAgent.paper_table2()
    np.testing.assert_array_equal(table2.rates, np.full(5, 5e3))
    np.testing.assert_array_equal(table2.lyapunov_Q, np.eye(4))


def _continuous(poles: Any, dt: float = 0.01) -> np.ndarray:
    return np.log(np.asarray(poles, dtype=complex)) / dt


def test_observer_poles_are_what_the_docstring_says() -> None:
    """Every estimation-error pole is faster than every regulator pole; the slowest pair 10× the dominant one."""
    agent = ObserverLQRAgent()
    est, reg = _continuous(agent.estimator_poles), _continuous(agent.lqr.poles)
    assert est.shape == (5,)  # [x, ẋ, θ, θ̇] and the terrain force d
    np.testing.assert_allclose(
        _sorted(est), _sorted([-68.6, -35.0 + 59.4j, -35.0 - 59.4j, -12.9 + 12.8j, -12.9 - 12.8j]), atol=0.1
    )
    np.testing.assert_allclose(_sorted(reg), _sorted([-12.55, -5.26, -1.18 + 0.77j, -1.18 - 0.77j]), atol=0.01)
    assert est.real.max() < reg.real.min()
    assert est.real.max() < 10.0 * reg.real.max()
    # The previous model (white cart 100 N and push 200 N, no d state), as the docstring reports it.
    four = _continuous(ObserverLQRAgent(process_noise_std=100.0, slope_noise_std=0.0).estimator_poles)
    np.testing.assert_allclose(
        _sorted(four), _sorted([-40.6 + 40.5j, -40.6 - 40.5j, -12.8 + 12.8j, -12.8 - 12.8j]), atol=0.1
    )
    # The cart-force channel alone (the oldest model) leaves a mode at −1.59 ± 0.84j, not even 2× the dominant pair.
    old = control.dlqe(agent.Ad, agent.Bd, OUTPUT_MATRIX, np.array([[100.0**2]]), np.diag(np.square(agent.noise_std)))[
        2
    ]
    assert _continuous(old).real.max() > 2.0 * reg.real.max()


def test_terrain_force_state_enters_along_the_force_and_removes_the_bias() -> None:
    """A constant 50 N at the cart (linear model, no noise): d̂ finds it and the velocity estimates are exact;
    the filter without d keeps them biased (0.098 m/s, 0.053 rad/s). Compensation makes the loop offset free."""
    agent = ObserverLQRAgent()
    np.testing.assert_array_equal(agent.Af[:4, 4:], agent.Bd)
    assert agent.Af[4, 4] == 1.0 and agent.Bf[4, 0] == 0.0 and agent.Kf[0, 4] == 0.0

    def hold(a: ObserverLQRAgent) -> tuple[np.ndarray, float, float]:
        s, state = np.zeros(4), None
        for _ in range(600):
            action, state = a.predict(np.array([[s[0], s[2], 0.0, 0.0]]), state=state)
            err = a.last_estimate[0] - s
            s = a.Ad @ s + a.Bd[:, 0] * (float(action[0, 0]) * a.max_force + 50.0)
        return err, float(a.last_disturbance[0]), float(s[0])

    err, d_hat, x = hold(agent)
    assert np.abs(err).max() < 1e-6 and d_hat == pytest.approx(50.0, abs=1e-3)
    assert x == pytest.approx(50.0 / agent.K[0, 0], rel=5e-3)  # the LQR's own offset d / K_1: d is not compensated
    err4, _, _ = hold(ObserverLQRAgent(process_noise_std=100.0, slope_noise_std=0.0))
    assert abs(err4[1]) > 0.09 and abs(err4[3]) > 0.05
    compensated = ObserverLQRAgent(compensate=True)
    assert compensated.Kf[0, 4] == 1.0
    np.testing.assert_allclose(_sorted(closed_loop(compensated).poles()), _sorted(compensated.poles), atol=1e-8)
    _, d_hat, x = hold(compensated)
    assert d_hat == pytest.approx(50.0, abs=1e-3) and abs(x) < 1e-4


def test_push_channel_is_the_envs_physics() -> None:
    """The push column of G, pushed through the linearisation, matches a finite difference of segway_rhs."""
    from segway_env.dynamics import segway_rhs

    p = SegwayParams()
    G = disturbance_inputs(p, 0.01)
    A, B = linearize(p)
    sysd = control.c2d(control.ss(A, B, np.eye(4), 0), 0.01, "zoh")
    np.testing.assert_allclose(G[:, :1], sysd.B, rtol=1e-12)
    acc = np.asarray(segway_rhs(0.0, np.zeros(4), np.array([0.0, 10.0]), p)) / 10.0
    assert G[3, 1] == pytest.approx(acc[3] * 0.01, rel=0.01)  # ≈ dt · θ̈ per N at the rider


def test_statespace_matches_predict_in_the_linear_regime(agent: Any) -> None:
    """Run the controller's state space and the agent side by side on the same small inputs."""
    ctrl = agent.as_statespace()
    rng = np.random.default_rng(0)
    obs = rng.normal(0.0, 1e-3, size=(40, agent.obs_dim))
    frozen = isinstance(agent, MRACAgent)  # its frozen-gain view holds at the first step of an episode (e = 0)
    z = np.zeros(ctrl.nstates)
    state = None
    starts = np.array([True])
    if ctrl.nstates and agent.env_id == "SegwayMeasured-v0":
        z = np.zeros(ctrl.nstates)  # the observer's fresh-episode estimate [y_x, 0, y_θ, 0(, d = 0)]
        z[0], z[2] = obs[0, 0], obs[0, 1]
    for o in obs:
        expected = (ctrl.C @ z + ctrl.D @ o).item() if ctrl.nstates else (ctrl.D @ o).item()
        action, state = agent.predict(o[None, :], state=state, episode_start=starts)
        starts = np.array([frozen])
        assert float(action[0, 0]) == pytest.approx(expected, rel=1e-6, abs=1e-12)
        if ctrl.nstates:
            z = ctrl.A @ z + ctrl.B @ o


# ---------------------------------------------------------------------------------------------- refusals
@pytest.mark.parametrize("cls", ALL, ids=lambda c: c.__name__)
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
    with pytest.raises(ValueError, match="push_noise_std must be finite and > 0"):
        ObserverLQRAgent(push_noise_std=-1.0)
    with pytest.raises(ValueError, match="force_limit must be finite and > 0"):
        ObserverLQRAgent(force_limit=0.0)
    with pytest.raises(ValueError, match="slope_noise_std must be finite and >= 0"):
        ObserverLQRAgent(slope_noise_std=-1.0)
    with pytest.raises(ValueError, match="compensate=True needs a disturbance state"):
        ObserverLQRAgent(slope_noise_std=0.0, compensate=True)
    with pytest.raises(TypeError, match="compensate must be a bool"):
        ObserverLQRAgent(compensate=1)  # type: ignore[arg-type]


def test_mrac_refuses_bad_options() -> None:
    with pytest.raises(ValueError, match="modification must be one of"):
        MRACAgent(modification="leakage")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"gamma_x\[2\] must be finite and >= 0"):
        MRACAgent(gamma_x=[1.0, 1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match="gamma must be finite and >= 0"):
        MRACAgent(gamma=-1.0)
    with pytest.raises(ValueError, match="channel_scale must be 5 finite sizes > 0"):
        MRACAgent(channel_scale=(1.0, 1.0, 0.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="dead_zone must be finite and >= 0"):
        MRACAgent(dead_zone=-0.1)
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
