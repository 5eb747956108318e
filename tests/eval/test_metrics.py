"""Per-episode metrics against known answers, and their aggregates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from eval_test_agents import ConstantAgent

from eval.metrics import (
    FALL_COST_RATE,
    METRIC_NAMES,
    Trajectory,
    aggregate,
    bootstrap_indices,
    episode_metrics,
    fit_sinusoid,
    step_metrics,
    summarize,
)
from eval.runner import run_scenario
from eval.scenarios import Scenario
from segway_env import CostWeights
from segway_env.dynamics import rk4_step


def test_zero_force_at_rest_gives_the_known_cost(rest_scenario: Scenario) -> None:
    # x stays 0 while r = 1 m: cost rate q_x·1² = 1 per s for 10 s, nothing else moves.
    run = run_scenario(ConstantAgent(0.0), rest_scenario)
    m = run.episodes[0].metrics
    assert m["fell"] is False
    assert m["J"] == pytest.approx(10.0 * CostWeights().position, rel=1e-12)
    assert m["rmse"] == pytest.approx(1.0)
    assert m["iae"] == pytest.approx(10.0)
    assert m["max_tilt"] == 0.0
    assert m["control_energy"] == 0.0 and m["peak_force"] == 0.0
    assert m["steady_state_error"] == pytest.approx(1.0)
    assert math.isnan(float(m["rise_time"])) and math.isnan(float(m["settling_time"]))
    assert run.episodes[0].trajectory.steps == 1000


def test_a_fall_counts_its_terminal_step_and_is_charged_for_the_rest(fall_scenario: Scenario) -> None:
    # Independent simulation with the dynamics alone: constant F = 500 N from rest until |θ| > 0.6.
    w, dt, n = CostWeights(), 0.01, 1000
    s = np.zeros(4)
    j, k = 0.0, 0
    while True:
        j += dt * sum(float(v) for v in w.terms(s, 0.0, 0.0, 1.0).values())
        s = rk4_step(s, (500.0, 0.0), dt, None)
        k += 1
        if abs(s[2]) > 0.6:
            break
    expected = j + (n - k) * dt * FALL_COST_RATE
    run = run_scenario(ConstantAgent(1.0), fall_scenario)
    ep = run.episodes[0]
    assert ep.metrics["fell"] is True
    assert ep.trajectory.steps == k  # the terminal period is counted
    assert ep.metrics["J"] == pytest.approx(expected, rel=1e-9)
    assert float(ep.metrics["max_tilt"]) > 0.6  # the final (fallen) state is included
    assert ep.metrics["peak_force"] == 500.0
    assert ep.metrics["control_energy"] == pytest.approx(500.0**2 * k * dt)


def test_step_metrics_of_a_first_order_response() -> None:
    t = np.arange(0, 10.0001, 0.001)
    m = step_metrics(t, 2.0 * (1 - np.exp(-t / 0.5)), 2.0)
    assert m["rise_time"] == pytest.approx(0.5 * math.log(9.0), abs=2e-3)
    assert m["settling_time"] == pytest.approx(0.5 * math.log(50.0), abs=2e-3)
    assert m["overshoot"] == 0.0


def test_step_metrics_of_an_underdamped_response() -> None:
    zeta, wn = 0.3, 2.0
    t = np.arange(0, 20.0, 0.0005)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    m = step_metrics(t, y, 1.0)
    assert m["overshoot"] == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-3)
    assert 0 < m["settling_time"] < 4.5 / (zeta * wn)


def test_never_settling_is_nan_not_a_number() -> None:
    t = np.linspace(0, 5, 501)
    m = step_metrics(t, 0.5 * np.ones_like(t), 1.0)
    assert math.isnan(m["rise_time"]) and math.isnan(m["settling_time"])
    with pytest.raises(ValueError, match="amplitude"):
        step_metrics(t, t, 0.0)


def test_sine_metrics_recover_gain_and_lag() -> None:
    dt, n = 0.01, 2000
    t = np.arange(n + 1, dtype=np.float64) * dt
    omega, ratio, lag = 2.0, 0.7, math.radians(40.0)
    r = 0.25 * np.sin(omega * t)
    x = 0.25 * ratio * np.sin(omega * t - lag)
    state = np.zeros((n + 1, 4))
    state[:, 0] = x
    state[:, 2] = 0.1 * np.sin(omega * t)
    traj = Trajectory(dt, n, t, state, r, np.zeros(n), np.ones(n), False)
    m = episode_metrics(traj, sine=(0.25, omega), sine_fit_start=8.0)
    assert m["amplitude_ratio"] == pytest.approx(ratio, rel=1e-6)
    assert m["phase_lag"] == pytest.approx(40.0, abs=1e-4)
    assert m["tilt_gain"] == pytest.approx(0.4, rel=1e-6)
    amp, phase = fit_sinusoid(t, x, omega)
    assert amp == pytest.approx(0.25 * ratio) and phase == pytest.approx(-lag)


def test_trajectory_rejects_inconsistent_arrays() -> None:
    with pytest.raises(ValueError, match="Trajectory arrays disagree"):
        Trajectory(0.01, 10, np.zeros(3), np.zeros((3, 4)), np.zeros(2), np.zeros(2), np.zeros(2), False)


def test_aggregate_worst_cvar_and_interval() -> None:
    v = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 100.0])
    idx = bootstrap_indices(v.size, 500, np.random.default_rng(0))
    a = aggregate(v, idx)
    assert a["worst"] == 100.0
    assert a["cvar"] == pytest.approx((9.0 + 100.0) / 2)  # worst 20 % of 10 episodes
    assert a["ci_low"] < a["mean"] < a["ci_high"]
    assert a["std"] == pytest.approx(float(np.std(v, ddof=1)))
    nan = aggregate([math.nan, math.nan])
    assert nan["n"] == 0 and math.isnan(nan["mean"])


def test_summarize_aggregates_every_metric_and_skips_undefined_values() -> None:
    base = {name: 1.0 for name in METRIC_NAMES}
    rows = [
        {**base, "fell": False, "J": 1.0, "rise_time": 2.0},
        {**base, "fell": True, "J": 3.0, "rise_time": math.nan},
    ]
    s = summarize(rows, bootstrap_indices(2, 100, np.random.default_rng(1)))
    assert s["episodes"] == 2 and s["fall_rate"] == 0.5
    j, rise = s["J"], s["rise_time"]
    assert isinstance(j, dict) and isinstance(rise, dict)
    assert j["mean"] == 2.0 and j["worst"] == 3.0 and j["ci_low"] <= 2.0 <= j["ci_high"]
    assert rise["n"] == 1 and rise["mean"] == 2.0 and math.isnan(rise["ci_low"])
