"""The practitioner's PID: filtered derivative, lean limit, back-calculation anti-windup."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from baselines import PIDAgent, rollout
from segway_env import StepReference


def test_the_derivative_acts_on_a_low_passed_rate() -> None:
    agent = PIDAgent(ki_theta=0.0, derivative_filter=0.02)  # at x = r, ẋ = ṙ = 0 the position loop asks no lean
    alpha = 1.0 - math.exp(-0.01 / 0.02)
    obs = np.array([0.0, 0.0, 0.0, 0.1, 0.0, 0.0])  # a tilt rate alone
    a1, state = agent.predict(obs)
    a2, _ = agent.predict(obs, state)
    assert float(a1[0]) * agent.max_force == pytest.approx(agent.kd_theta * 0.1 * alpha, rel=1e-6)
    assert float(a2[0]) * agent.max_force == pytest.approx(agent.kd_theta * 0.1 * (1 - (1 - alpha) ** 2), rel=1e-6)
    raw = PIDAgent(ki_theta=0.0, derivative_filter=0.0)
    assert raw.state_names == () and float(raw.predict(obs)[0][0]) * 500.0 == pytest.approx(
        raw.kd_theta * 0.1, rel=1e-6
    )


def test_the_commanded_lean_is_limited() -> None:
    agent = PIDAgent(ki_theta=0.0, derivative_filter=0.0, max_lean=0.05)
    far = np.array([0.0, 0.0, 0.0, 0.0, 10.0, 0.0])  # 10 m behind the reference
    action, _ = agent.predict(far)
    assert float(action[0]) * agent.max_force == pytest.approx(-agent.kp_theta * 0.05, rel=1e-6)


def test_back_calculation_keeps_the_angle_integrator_from_winding_up() -> None:
    """Held at a tilt the actuator cannot correct, the integrator settles where back-calculation balances the error."""
    obs = np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.0])  # kp_theta · 0.3 rad is above 500 N
    z = {}
    for label, agent in (("aw", PIDAgent()), ("none", PIDAgent(tracking_time=1e9))):
        state = None
        for _ in range(300):
            _, state = agent.predict(obs, state)
        assert state is not None
        z[label] = float(state[0][0, agent.state_names.index("z_theta")])
    assert z["none"] == pytest.approx(3.0 * 0.3, rel=1e-6)  # ∫ 0.3 rad over 3 s, and growing
    # e + (F_sat − F) / (k_i T_t) = 0 with F = k_p e + k_i z and F_sat = 500 N: z = (500 + e k_i T_t − k_p e) / k_i.
    agent = PIDAgent()
    e = 0.3
    balance = (500.0 + e * agent.ki_theta * agent.tracking_time - agent.kp_theta * e) / agent.ki_theta
    assert z["aw"] == pytest.approx(balance, rel=1e-3)


def test_keeps_the_rider_from_a_saturating_tilt_the_textbook_cascade_drops() -> None:
    env = gym.make("Segway-v0", rider_mass_range=None)
    options = {"reference": StepReference(0.0), "initial_state": [0.0, 0.0, 0.3, 0.0]}
    textbook = PIDAgent(kd_theta=700.0, derivative_filter=0.0, max_lean=10.0, tracking_time=1e9)
    assert rollout(textbook, env, seed=0, options=options).fell
    assert not rollout(PIDAgent(), env, seed=0, options=options).fell


def test_refuses_bad_practitioner_options() -> None:
    with pytest.raises(ValueError, match="derivative_filter must be finite and >= 0"):
        PIDAgent(derivative_filter=-0.01)
    with pytest.raises(ValueError, match="max_lean must be finite and > 0"):
        PIDAgent(max_lean=0.0)
    with pytest.raises(ValueError, match="tracking_time must be finite and > 0"):
        PIDAgent(tracking_time=0.0)
