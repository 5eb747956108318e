"""Frequency analysis: closed loops, ‖T‖∞, unstable loops, margins, finite-difference linearisation."""

from __future__ import annotations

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
    ctrl, source = controller_of(agent)
    assert source == "as_statespace" and ctrl is not None
    cl = closed_loop(ctrl, "state", 100.0)
    from segway_env.dynamics import linearize

    a, b = linearize()
    expected = np.linalg.eigvals(a + b @ (agent.k.reshape(1, 4) * 500.0))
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
    assert fd.source == "finite differences"
    for a, b in zip(exact.points, fd.points, strict=True):
        assert b.hinf_x == pytest.approx(a.hinf_x, rel=1e-3)
        assert b.gm_lower == pytest.approx(a.gm_lower, rel=1e-3)


def test_a_stateful_policy_without_statespace_is_not_linearised() -> None:
    rep = analyse_agent(CountingAgent(with_statespace=False))
    assert rep.points == [] and rep.source.startswith("n/a")
    assert len(FREQUENCIES) == 600
