"""Frequency analysis: closed loops, ‖T‖∞, unstable loops, margins, finite-difference linearisation."""

from __future__ import annotations

from typing import Any

import control
import numpy as np
import pytest
from eval_test_agents import CountingAgent, GainAgent

from eval.frequency import FREQUENCIES, analyse_agent, closed_loop, controller_of, hinf_norm, reference_transfer


class DiscreteGain(GainAgent):
    """The same static gain declared as a discrete controller at dt = 0.01 s (ZOH plant)."""

    def as_statespace(self) -> control.StateSpace:
        return control.ss(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((1, 0)), self.gain.reshape(1, 6), 0.01)


def test_static_lqr_closed_loop_poles_are_the_lqr_poles() -> None:
    agent = GainAgent()
    ctrl, lin = controller_of(agent)
    # A continuous static gain runs once a period: analysed as the same gain, sampled (ZOH plant at dt).
    assert lin.source == "as_statespace, ZOH at dt" and ctrl is not None and ctrl.dt == 0.01
    cl = closed_loop(ctrl, "state", 100.0)
    from scipy.linalg import expm

    from segway_env.dynamics import linearize

    a, b = linearize()
    block = expm(np.block([[a, b], [np.zeros((1, 5))]]) * 0.01)
    ad, bd = block[:4, :4], block[:4, 4:]
    expected = np.linalg.eigvals(ad + bd @ (agent.k.reshape(1, 4) * 500.0))
    np.testing.assert_allclose(np.sort_complex(control.poles(cl)), np.sort_complex(expected), rtol=1e-9)
    t = reference_transfer(cl)
    assert float(np.abs(control.dcgain(t[0, 0]))) == pytest.approx(1.0, rel=1e-9)  # no steady-state error


@pytest.mark.parametrize("agent", [GainAgent(), DiscreteGain()], ids=["continuous", "discrete"])
def test_hinf_matches_the_peak_of_a_dense_response(agent: GainAgent) -> None:
    ctrl, _ = controller_of(agent)
    assert ctrl is not None
    t = reference_transfer(closed_loop(ctrl, "state", 120.0))
    w = np.logspace(-2, np.log10(0.999 * np.pi / 0.01), 20000)
    peak = float(np.max(np.abs(control.frequency_response(t[0, 0], w).complex)))
    assert hinf_norm(t[0, 0]) == pytest.approx(peak, rel=1e-3)


def test_an_unstable_closed_loop_is_reported_unstable_not_a_number() -> None:
    rep = analyse_agent(GainAgent(scale=0.5))
    stable = {p.rider_mass: p.stable for p in rep.points}
    assert stable[40.0] and not stable[160.0]
    for p in rep.points:
        if not p.stable:
            s = p.summary()
            assert s["hinf_x"] is None and s["phase_margin"] is None and s["disk_margin"] is None


def test_margins_read_with_the_nyquist_criterion() -> None:
    rep = analyse_agent(DiscreteGain())
    for p in rep.points:
        assert p.stable and p.open_loop_unstable_poles == 1
        assert p.gm_lower is not None and p.gm_upper is not None and p.gm_lower < 1.0 < p.gm_upper
        assert p.phase_margin is not None and p.disk_phase_margin is not None
        assert p.phase_margin >= p.disk_phase_margin - 1e-6  # the disk margin is the more conservative one
        assert p.nyquist_encirclements == -1 and p.nyquist_consistent


def test_finite_differences_recover_a_static_policy() -> None:
    exact = analyse_agent(GainAgent())
    fd = analyse_agent(GainAgent(with_statespace=False))
    assert fd.source == "finite differences" and fd.discrete
    for a, b in zip(exact.points, fd.points, strict=True):
        assert b.hinf_x == pytest.approx(a.hinf_x, rel=1e-3)
        assert b.gm_lower == pytest.approx(a.gm_lower, rel=1e-3)


def test_a_stateful_policy_without_statespace_is_not_linearised() -> None:
    rep = analyse_agent(CountingAgent(with_statespace=False))
    assert rep.points == [] and rep.source.startswith("n/a")
    assert len(FREQUENCIES) == 600


def _radius(ad: np.ndarray, bd: np.ndarray, k: np.ndarray, c: complex) -> float:
    """Spectral radius of the sampled closed loop with the loop gain multiplied by the complex number ``c``."""
    return float(np.max(np.abs(np.linalg.eigvals(ad + c * (bd @ k)))))


def test_sampled_data_margins_match_the_closed_loop_eigenvalues_under_gain_and_phase_perturbation() -> None:
    # The discrete LQR at dt: perturb its loop by a gain factor or a phase rotation e^{jφ} at the plant
    # input and read stability off the eigenvalues of the ZOH closed loop, independently of the margins code.
    from baselines import LQRAgent, linear_plant
    from segway_env import SegwayParams

    agent = LQRAgent()
    rep = analyse_agent(agent, masses=[100.0])
    (p,) = rep.points
    assert rep.discrete and p.stable and p.gm_lower is not None and p.phase_margin is not None
    plant = linear_plant(SegwayParams(), 500.0, agent.dt)
    ad, bd = np.asarray(plant.A), np.asarray(plant.B)
    k = np.asarray(agent.as_statespace().D)[:, :4]
    assert _radius(ad, bd, k, 1.0) < 1.0
    assert _radius(ad, bd, k, 1.02 * p.gm_lower) < 1.0 < _radius(ad, bd, k, 0.98 * p.gm_lower)
    if p.gm_upper is not None and np.isfinite(p.gm_upper):
        assert _radius(ad, bd, k, 0.98 * p.gm_upper) < 1.0 < _radius(ad, bd, k, 1.02 * p.gm_upper)
    pm = np.radians(p.phase_margin)
    for sign in (1.0, -1.0):
        assert _radius(ad, bd, k, np.exp(1j * sign * 0.98 * pm)) < 1.0
    assert max(_radius(ad, bd, k, np.exp(1j * s * 1.02 * pm)) for s in (1.0, -1.0)) > 1.0


class BiasedGain(GainAgent):
    """A static policy with a constant force bias, seen only through predict (like a learned policy)."""

    def __init__(self, bias: float) -> None:
        super().__init__(with_statespace=False)
        self.bias = bias

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> Any:
        action, state = super().predict(observation, state, episode_start, deterministic)
        return np.asarray(action) + np.float32(self.bias), state


def test_a_biased_policy_is_linearised_at_its_own_equilibrium_and_the_bias_is_reported() -> None:
    plain, biased = analyse_agent(GainAgent(with_statespace=False)), analyse_agent(BiasedGain(0.1))
    assert biased.bias_force == pytest.approx(0.1 * 500.0, rel=1e-5)
    # a = g·obs + b vanishes at x* = −b / g_x on the line of rest states [x, 0, 0, 0, 0, 0].
    g_x = float(GainAgent().gain[0])
    assert biased.equilibrium_offset == pytest.approx(-0.1 / g_x, rel=1e-4)
    assert plain.equilibrium_offset == pytest.approx(0.0, abs=1e-9) and plain.bias_force == pytest.approx(0.0, abs=1e-6)
    for a, b in zip(plain.points, biased.points, strict=True):
        assert b.gm_lower == pytest.approx(a.gm_lower, rel=1e-3)


def test_tracking_bandwidth_is_where_the_tracking_error_reaches_one_over_root_two() -> None:
    from baselines import LQRAgent

    ctrl, _ = controller_of(LQRAgent())
    assert ctrl is not None
    (p,) = analyse_agent(LQRAgent(), masses=[100.0]).points
    assert p.tracking_bandwidth is not None and p.tracking_limit is not None
    assert p.tracking_bandwidth < p.tracking_limit < p.bandwidth  # type: ignore[operator]
    t = reference_transfer(closed_loop(ctrl, "state", 100.0))[0, 0]
    for w, level in ((p.tracking_bandwidth, 1 / np.sqrt(2)), (p.tracking_limit, 1.0)):
        err = abs(1.0 - complex(np.asarray(control.frequency_response(t, [w]).complex).ravel()[0]))
        assert err == pytest.approx(level, rel=2e-2)
