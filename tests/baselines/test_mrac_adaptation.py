"""MRAC's adaptation on the benchmark scenarios: where it helps its frozen twin, where it does not, no falls.

The numbers are the ones :class:`baselines.MRACAgent`'s docstring quotes (measured with the board's
seeds); here on the first seeds of each scenario so that the tests stay short.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from baselines import MRACAgent
from eval.adaptation import adaptation_gain
from eval.runner import ScenarioRun, run_scenario
from eval.scenarios import get_scenario, scenario_with_episodes
from segway_env import CostWeights


def _run(agent: Any, name: str, episodes: int) -> ScenarioRun:
    return run_scenario(agent, scenario_with_episodes(get_scenario(name), episodes))


def _gains(agent: MRACAgent) -> dict[str, float]:
    runs = {"mass-sweep": _run(agent, "mass-sweep", 1), "mass-step": _run(agent, "mass-step", 2)}
    gain = adaptation_gain(agent, runs)
    assert gain is not None
    return {c["condition"]: c["gain"] for c in gain["conditions"]} | {"summary": gain["summary"]}


def test_unit_mapping_of_the_rates() -> None:
    """Γ_i = γ F²/d_i² in the paper's units (N²·s per unit²); Table 2 is 5·10³ on every channel, Q_L = I."""
    agent = MRACAgent()
    np.testing.assert_allclose(agent.rates, [2.5e5, 2.5e5, 2.5e7, 1e6, 2.5e5])
    np.testing.assert_allclose(MRACAgent(gamma=5.0).rates, 5.0 * agent.rates)
    table2 = MRACAgent.paper_table2()
    np.testing.assert_array_equal(table2.rates, np.full(5, 5e3))
    np.testing.assert_array_equal(table2.lyapunov_Q, np.eye(4))
    assert (table2.normalization, table2.dead_zone, table2.modification) == (0.0, 0.0, "none")
    # Table 2 in the dimensionless units of γ: 5e3 · 1² / 500² = 0.02 /s on x, ẋ, r and 5e3 · 0.1² / 500² = 2·10⁻⁴
    # on θ (100× less), against γ = 1 on every channel by default.
    dimless = table2.rates * agent.channel_scale**2 / agent.max_force**2
    np.testing.assert_allclose(dimless[[0, 1, 4]], 0.02)
    assert dimless[2] == pytest.approx(2e-4)
    np.testing.assert_allclose(agent.rates * agent.channel_scale**2 / agent.max_force**2, agent.gamma)


@pytest.mark.slow
def test_adaptation_gain_where_the_docstring_says() -> None:
    """Above 1 on every step off nominal, the light riders' sine and cargo off; below 1 on the heavy sine.

    Measured (1 seed on mass-sweep, 2 on mass-step): step 1.024 (40 kg) / 1.079 (160 kg), sine 1.066 (40 kg)
    / 0.946 (160 kg), cargo off 1.02, cargo on 0.98, summary 1.012. The board's seeds give the docstring's.
    """
    g = _gains(MRACAgent())
    for m in (40, 60, 80, 120, 140, 160):
        assert g[f"step m={m} kg"] > 1.0
    assert g["step m=160 kg"] > 1.06 and g["step m=40 kg"] > 1.015
    assert g["sine m=40 kg"] > 1.05 and g["sine m=60 kg"] > 1.02
    assert g["cargo off -40 kg"] > 1.01
    # Following the lagging reference model costs J where the heavier rider would track better without it.
    assert g["sine m=160 kg"] < 0.97 and g["cargo on +40 kg"] < 1.0
    assert g["summary"] > 1.008
    assert g["step m=100 kg"] == pytest.approx(1.0, abs=1e-4)


@pytest.mark.slow
def test_the_cost_to_go_weight_makes_pushes_cheap() -> None:
    """push, 8 seeds: J(frozen) / J(adaptive) 1.04 with Q_L = Q + KᵀRK; 0.70 with the cost weights Q alone."""

    def ratio(agent: MRACAgent) -> float:
        a, f = _run(agent, "push", 8), _run(agent.frozen_twin(), "push", 8)
        assert not any(ep.metrics["fell"] for ep in a.episodes)
        return float(np.mean([ep.metrics["J"] for ep in f.episodes]) / np.mean([ep.metrics["J"] for ep in a.episodes]))

    assert ratio(MRACAgent()) > 1.0
    assert ratio(MRACAgent(lyapunov_Q=CostWeights().state_matrix, gamma=5.0, dead_zone=0.01)) < 0.75


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "episodes"),
    [("mass-sweep", 1), ("mass-step", 2), ("push", 4), ("delay", 4), ("saturation", 4), ("tilt", 1), ("noise", 4)],
)
def test_mrac_never_falls(name: str, episodes: int) -> None:
    run = _run(MRACAgent(), name, episodes)
    assert not any(ep.metrics["fell"] for ep in run.episodes)


@pytest.mark.slow
def test_delay_costs_little_at_the_default_rate() -> None:
    """40 ms delay, 4 seeds: the adaptation chases unmodelled dynamics; γ = 1 costs ≈ 4 %, γ = 10 ≈ 10×."""

    def ratio(agent: MRACAgent) -> float:
        a, f = _run(agent, "delay", 4), _run(agent.frozen_twin(), "delay", 4)
        return float(np.mean([ep.metrics["J"] for ep in f.episodes]) / np.mean([ep.metrics["J"] for ep in a.episodes]))

    assert ratio(MRACAgent()) > 0.93
    unhedged = ratio(MRACAgent(gamma=10.0, saturation_threshold=None))
    assert unhedged < 0.3
    # The shortfall estimate reads the delayed force as a shortfall at each fast change and does not adapt there.
    assert ratio(MRACAgent(gamma=10.0)) > unhedged


@pytest.mark.slow
def test_rough_terrain_rider_the_frozen_twin_drops_stays_up() -> None:
    """rough-terrain seed position 17 (of the board's 32): the LQR falls, MRAC does not; MRAC never falls on 0–23."""
    pytest.importorskip("pymunk")
    scenario = scenario_with_episodes(get_scenario("rough-terrain"), 24)
    agent = MRACAgent()
    frozen = run_scenario(agent.frozen_twin(), scenario, episodes=[scenario.episodes[17]])
    assert frozen.episodes[0].metrics["fell"]
    run = run_scenario(agent, scenario)
    assert not any(ep.metrics["fell"] for ep in run.episodes)
