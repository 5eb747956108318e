"""Kalman-LQR on the board's own episodes: the two targets its docstring reports.

``push`` against the board's normaliser (MRAC) on every one of the scenario's seeds, with the
board's bootstrap interval, and the falls on the opt-in ``rough-terrain`` against the full-state
LQR on the same 32 riders.
"""

from __future__ import annotations

import pytest

from baselines import LQRAgent, MRACAgent, ObserverLQRAgent
from eval.runner import run_scenario
from eval.scenarios import get_scenario, scenario_with_episodes
from eval.scoring import score_agent


@pytest.mark.slow
def test_push_scores_at_least_0_6_against_mrac_on_every_seed() -> None:
    """Version 3's 256 seeds: 0.692 [0.63, 0.76]; the next 256, which the board does not run, 0.688 [0.63, 0.75]."""
    scenario = get_scenario("push")
    assert scenario.version == 3 and len(scenario.episodes) == 256
    longer = scenario_with_episodes(scenario, 512)
    assert longer.episodes[:256] == scenario.episodes
    costs = {}
    for name, agent in (("mrac", MRACAgent()), ("kalman-lqr", ObserverLQRAgent())):
        run = run_scenario(agent, longer)
        assert not any(ep.metrics["fell"] for ep in run.episodes), name
        costs[name] = run.condition_costs
    for part, expected in ((slice(0, 256), 0.692), (slice(256, 512), 0.688)):
        agent, mrac = ({c: j[part] for c, j in costs[k].items()} for k in ("kalman-lqr", "mrac"))
        score, low, high = score_agent({"push": agent}, {"push": mrac}).per_scenario["push"]
        assert score == pytest.approx(expected, abs=0.01)
        assert low > 0.6 and high < 0.8


@pytest.mark.slow
def test_rough_terrain_drops_no_more_riders_than_the_full_state_lqr() -> None:
    """The board's 32 riders on 4 cm humps and 1 cm roughness: 1 fall each (seed position 17)."""
    pytest.importorskip("pymunk")
    scenario = get_scenario("rough-terrain")
    falls = {
        name: [i for i, ep in enumerate(run_scenario(agent, scenario).episodes) if ep.metrics["fell"]]
        for name, agent in (("lqr", LQRAgent()), ("kalman-lqr", ObserverLQRAgent()))
    }
    assert len(falls["kalman-lqr"]) <= len(falls["lqr"]) == 1
    assert falls["kalman-lqr"] == [17]
