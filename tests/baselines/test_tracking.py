"""Closed-loop behaviour on the nonlinear env: the numbers the docstrings and the README quote.

Every expectation here was measured (``segway-paper`` prints the same figures); a failing test
means the behaviour changed, not that a tolerance needs loosening.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from baselines import LQRAgent, MPCAgent, MRACAgent, ObserverLQRAgent, PIDAgent, rollout, step_metrics
from tests.baselines.conftest import step_episode

MASSES = (40.0, 70.0, 100.0, 130.0, 160.0)

# 1 m step from rest at the nominal 100 kg rider: (settling time 2 % bound s, steady-state error bound m).
# Measured: LQR 2.87 s / <0.1 mm, Kalman-LQR 2.89 s / ~6 mm (sensor noise makes the cart wander),
# MRAC 2.85 s / 0.4 mm, PID 4.55 s (its slow angle-integrator mode is still decaying at 10 s).
NOMINAL_STEP = {
    "LQRAgent": (3.2, 1e-3),
    "LQRFeedForwardAgent": (3.2, 1e-3),  # the same step response (ṙ = 0)
    "MPCAgent": (3.2, 1e-3),  # no constraint binds: the LQR
    "ObserverLQRAgent": (3.5, 0.02),
    "MRACAgent": (3.2, 1e-3),
    "PIDAgent": (5.0, 0.02),
}


def test_nominal_step(agent: Any) -> None:
    ep = step_episode(agent)
    m = step_metrics(ep)
    settle, sse = NOMINAL_STEP[type(agent).__name__]
    assert not ep.fell
    assert m["settling_time"] <= settle
    assert m["steady_state_error"] <= sse
    assert m["overshoot"] <= 0.05
    # The cart first backs off (the rider has to lean forward before the cart can go forward).
    assert ep.states[:, 0].min() < -0.1
    assert m["max_tilt"] < 0.2


def test_pid_is_slower_and_costlier_than_lqr() -> None:
    lqr, pid = step_episode(LQRAgent()), step_episode(PIDAgent())
    assert step_metrics(pid)["settling_time"] > 1.3 * step_metrics(lqr)["settling_time"]
    assert -pid.rewards.sum() > -lqr.rewards.sum()


def test_lqr_is_optimal_for_the_reward_near_the_upright() -> None:
    """Small step: the LQR (same weights as the reward) beats every non-adaptive agent's return.

    MRAC, started at the LQR's gains, adapts to the small sampled-data / nonlinear model error at
    the nominal rider: measured returns LQR −1.1750343, MRAC −1.1750337 (5·10⁻⁷ relative), PID −1.2633.
    """
    returns = {}
    for agent in (LQRAgent(), MRACAgent(), PIDAgent()):
        env = gym.make("Segway-v0", rider_mass_range=None)
        ep = rollout(agent, env, seed=0, options={"reference": "step", "initial_state": [0.05, 0.0, 0.02, 0.0]})
        returns[agent.name] = ep.rewards.sum()
    assert returns["LQR"] > returns["PID"]
    assert returns["MRAC"] == pytest.approx(returns["LQR"], rel=1e-5)


@pytest.mark.parametrize("rider_mass", MASSES)
def test_mass_sweep_step_stays_up(agent: Any, rider_mass: float) -> None:
    """Every agent keeps every rider of 40–160 kg upright on a 1 m step and settles inside 7 s."""
    ep = step_episode(agent, rider_mass=rider_mass)
    assert not ep.fell
    assert step_metrics(ep)["settling_time"] < 7.0


def _settling(agent: Any, masses: tuple[float, ...] = MASSES) -> list[float]:
    return [step_metrics(step_episode(agent, rider_mass=m))["settling_time"] for m in masses]


def test_mrac_adaptation_lowers_the_step_cost_off_nominal() -> None:
    """Adaptation at work: MRAC's 1 m step costs less than its frozen twin (the LQR) at every off-nominal mass.

    Measured cost (sum of the env's per-step cost) at 40 / 70 / 100 / 130 / 160 kg: LQR 1.4175 / 1.4204 /
    1.4600 / 1.5646 / 1.8045, MRAC 1.3827 / 1.4095 / 1.4600 / 1.5417 / 1.6676; Table 2 (paper_table2)
    1.4145 / 1.4195 / 1.4600 / 1.5625 / 1.7908, barely adapting.
    """

    def costs(agent_factory: Any) -> np.ndarray:
        return np.array([-step_episode(agent_factory(), rider_mass=m).rewards.sum() for m in MASSES])

    lqr, mrac, frozen, table2 = (
        costs(LQRAgent),
        costs(MRACAgent),
        costs(lambda: MRACAgent(gamma=0.0)),
        costs(MRACAgent.paper_table2),
    )
    np.testing.assert_allclose(frozen, lqr, rtol=1e-9)  # the frozen twin is the LQR
    off = np.array(MASSES) != 100.0
    assert mrac[~off] == pytest.approx(lqr[~off], rel=1e-6)  # nominal rider: nothing to adapt
    assert np.all(mrac[off] < lqr[off])
    assert lqr[-1] / mrac[-1] > 1.07  # 160 kg: 8 % cheaper
    assert np.all(lqr[off] / table2[off] < 1.01)  # Table 2's rates in the paper's units barely adapt


@pytest.mark.parametrize(
    ("delay", "expected_falls"),
    [(4, set()), (6, set()), (7, {"PID", "Kalman-LQR"})],
)
def test_actuation_delay_record(delay: int, expected_falls: set[str]) -> None:
    """Which agents drop the nominal rider on a 1 m step when the force acts ``delay`` periods late."""
    agents = {
        "LQR": LQRAgent(),
        "Kalman-LQR": ObserverLQRAgent(),
        "MRAC": MRACAgent(),
        "MRAC γ=100": MRACAgent(gamma=100.0),  # 100× the default rate: still up (projection bounds the gains)
        "MPC": MPCAgent(),
        "PID": PIDAgent(),
    }
    falls = set()
    for label, agent in agents.items():
        env = gym.make(agent.env_id, rider_mass_range=None, actuation_delay=delay)
        ep = rollout(agent, env, seed=0, options={"reference": "step", "initial_state": [0.0, 0.0, 0.0, 0.0]})
        if ep.fell:
            falls.add(label)
    assert falls == expected_falls


def _sine_falls(agent: Any, rider_mass: float) -> bool:
    env = gym.make(agent.env_id, rider_mass_range=None)
    return rollout(agent, env, seed=0, options={"reference": "sine", "rider_mass": rider_mass}).fell


@pytest.mark.parametrize("cls", [LQRAgent, ObserverLQRAgent, MRACAgent], ids=lambda c: c.__name__)
def test_sine_sweep_model_based_agents_never_fall(cls: type) -> None:
    agent = cls()
    assert not any(_sine_falls(agent, m) for m in MASSES)


def test_sine_sweep_pid_keeps_the_heavy_riders_the_unlimited_cascade_dropped() -> None:
    """The lean limit and the anti-windup keep the 130 and 160 kg riders on a 1 m, 1 rad/s sine.

    The textbook cascade (no lean limit, no back-calculation, raw rates) drops them within a second.
    """
    assert not any(_sine_falls(PIDAgent(), m) for m in MASSES)
    textbook = PIDAgent(kd_theta=700.0, derivative_filter=0.0, max_lean=10.0, tracking_time=1e9)
    assert {m: _sine_falls(textbook, m) for m in MASSES} == {
        40.0: False,
        70.0: False,
        100.0: False,
        130.0: True,
        160.0: True,
    }


def test_kalman_estimate_converges_from_a_wrong_initial_estimate() -> None:
    agent = ObserverLQRAgent()
    env = gym.make("SegwayMeasured-v0", rider_mass_range=None)
    obs, info = env.reset(seed=4, options={"reference": "step", "initial_state": [0.0, 0.0, 0.03, 0.0]})
    wrong = info["state"] + np.array([0.3, -0.5, -0.05, 0.4])
    state: Any = (np.r_[wrong, 0.0][None, :],)  # [x, ẋ, θ, θ̇, d]: the terrain-force estimate starts at 0 N
    errors = []
    for _ in range(300):
        action, state = agent.predict(obs[None, :], state=state)
        errors.append(agent.last_estimate[0] - info["state"])
        obs, _, terminated, _, info = env.step(action[0])
        assert not terminated
    err = np.abs(np.array(errors))
    assert err[0, 0] > 0.1 and err[0, 1] > 0.1  # still wrong after the first correction
    # After 1 s the errors are at the level the sensor noise (5 mm, 2 mrad) allows.
    late = np.sqrt(np.mean(err[100:] ** 2, axis=0))
    assert late[0] < 0.0075 and late[2] < 0.003  # measured 4.8 mm, 1.8 mrad
    assert late[1] < 0.02 * err[0, 1] and late[3] < 0.2


def test_kalman_without_noise_is_exact_at_the_nominal_rider() -> None:
    """The paper's "error ≈ 1e-16" needs no noise, an exact initial estimate and the linear regime."""
    agent = ObserverLQRAgent()
    env = gym.make("SegwayMeasured-v0", rider_mass_range=None, sensor_noise_std=0.0)
    obs, info = env.reset(seed=0, options={"reference": "step", "initial_state": [0.0, 0.0, 0.0, 0.0]})
    state = None
    worst = 0.0
    for _ in range(500):
        action, state = agent.predict(obs, state=state)
        worst = max(worst, float(np.abs(agent.last_estimate[0] - info["state"]).max()))
        obs, _, _, _, info = env.step(action)
    assert 1e-6 < worst < 0.05  # not 1e-16: the plant is nonlinear (tilts of 0.1 rad), the filter linear


def _long_noisy_run(agent: MRACAgent, rider_mass: float, steps: int = 6000) -> tuple[bool, Any]:
    env = gym.make(
        "Segway-v0",
        rider_mass_range=None,
        max_episode_steps=steps,
        horizon=steps * 0.01,
        sensor_noise_std=[0.01, 0.01, 0.005, 0.02],
    )
    ep = rollout(agent, env, seed=3, options={"reference": "random", "rider_mass": rider_mass}, steps=steps)
    return ep.fell, ep.memories


@pytest.mark.slow
@pytest.mark.parametrize("rider_mass", [40.0, 160.0])
def test_mrac_gains_stay_bounded_over_long_noisy_runs(rider_mass: float) -> None:
    """60 s of noisy sensors and a random reference: the projection keeps every gain within ρ of its design.

    Seed 3 of the random reference keeps every agent up (seeds 1 and 2 jump by more than 2 m,
    which drops a 160 kg rider under LQR and under this MRAC).
    """
    drift = {}
    for modification in ("none", "sigma", "both"):
        agent = MRACAgent(modification=modification)
        fell, memories = _long_noisy_run(agent, rider_mass)
        assert not fell
        kx = np.array([m[1][0] for m in memories])
        rel = np.abs(kx - agent.kx0) / np.maximum(np.abs(agent.kx0), 1.0)
        assert np.all(np.isfinite(rel))
        drift[modification] = rel.max(axis=1)
    assert drift["both"].max() <= agent.projection_radius + 1e-12
    assert drift["sigma"][-1] < drift["none"][-1]


def test_mrac_saturation_record_and_hedging() -> None:
    """Actuator saturated at 175 N, 1 m step, seeds 0–5: the MRAC without its shortfall estimate drops seed 0."""

    def falls(agent: Any) -> list[int]:
        env = gym.make("Segway-v0", rider_mass_range=None, force_limit=175.0)
        return [s for s in range(6) if rollout(agent, env, seed=s, options={"reference": "step"}).fell]

    assert falls(LQRAgent()) == []
    assert falls(MRACAgent(saturation_threshold=None)) == [0]
    assert falls(MRACAgent()) == []  # the shortfall read from the state response
    assert falls(MRACAgent(force_limit=175.0, saturation_threshold=None)) == []  # told the limit


def test_mrac_neural_element_adapts_and_stays_bounded() -> None:
    agent = MRACAgent(hidden_units=8, modification="sigma")
    ep = step_episode(agent, rider_mass=40.0)
    assert not ep.fell
    w = np.array([m[3][0] for m in ep.memories])
    assert w.shape == (len(ep.memories), 8)
    assert np.abs(w).max() > 0.0 and np.all(np.isfinite(w))
    assert np.abs(w).max() <= 0.1 * agent.max_force * agent.projection_radius + 1e-12
