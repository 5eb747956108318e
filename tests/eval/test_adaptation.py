"""The adaptation gain: J(frozen twin) / J(adaptive) per condition, on the agent's own runs."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import LQRAgent, MRACAgent
from eval.adaptation import adaptation_gain, adaptation_markdown
from eval.runner import run_scenario
from eval.scenarios import get_scenario, scenario_with_episodes


def test_frozen_twin_is_the_lqr_action_for_action() -> None:
    twin, lqr = MRACAgent().frozen_twin(), LQRAgent()
    rng = np.random.default_rng(1)
    obs = rng.normal(0.0, 0.2, size=(16, 6))
    state = None
    for _ in range(20):
        a_twin, state = twin.predict(obs, state=state)
        np.testing.assert_allclose(a_twin, lqr.predict(obs)[0], rtol=1e-12, atol=1e-12)
        obs = obs + rng.normal(0.0, 0.05, size=obs.shape)
    assert np.all(state is not None and np.array_equal(state[1], np.tile(twin.kx0, (16, 1))))  # gains never move


@pytest.mark.slow
def test_adaptation_gain_on_mass_step() -> None:
    agent = MRACAgent()
    scenario = scenario_with_episodes(get_scenario("mass-step"), 1)
    gain = adaptation_gain(agent, {"mass-step": run_scenario(agent, scenario)})
    assert gain is not None
    conds = {c["condition"]: c for c in gain["conditions"]}
    assert len(conds) == 2
    for c in conds.values():
        assert c["gain"] == pytest.approx(c["J_frozen"] / c["J_adaptive"])
    # Measured (1 seed): cargo off 1.02 (adaptation helps), cargo on 0.97 (it costs a little).
    off = next(c for name, c in conds.items() if "off" in name)
    assert off["gain"] > 1.0
    assert gain["summary"] == pytest.approx(np.sqrt(np.prod([c["gain"] for c in conds.values()])))
    lines = adaptation_markdown([{"agent": "mrac", "adaptation": gain}])
    assert any("Adaptation gain" in line for line in lines) and any("summary" in line for line in lines)


def test_agents_without_a_frozen_twin_have_no_gain() -> None:
    assert adaptation_gain(LQRAgent(), {}) is None
    assert adaptation_gain(MRACAgent(), {"step": "n/a: not run"}) is None
    assert adaptation_markdown([{"agent": "lqr"}]) == []


def test_oracle_is_the_lqr_of_the_true_mass_switched_at_the_mass_step() -> None:
    from baselines import OracleLQRAgent
    from eval.adaptation import oracle_schedule
    from segway_env import SegwayParams

    rng = np.random.default_rng(2)
    obs = rng.normal(0.0, 0.2, size=(4, 6))
    nominal = OracleLQRAgent([(0.0, 100.0)])
    np.testing.assert_allclose(nominal.predict(obs)[0], LQRAgent().predict(obs)[0], rtol=1e-12)
    oracle = OracleLQRAgent([(0.0, 100.0), (0.05, 140.0)])  # switches after 5 periods
    heavy = LQRAgent(params=SegwayParams(m=140.0))
    state = None
    for k in range(7):
        action, state = oracle.predict(obs, state)
        expected = (LQRAgent() if k < 5 else heavy).predict(obs)[0]
        np.testing.assert_allclose(action, expected, rtol=1e-12)
    spec = next(e for e in get_scenario("mass-step").episodes if "on" in e.condition)
    assert oracle_schedule(spec) == [(0.0, 100.0), (5.0, 140.0)]
    with pytest.raises(ValueError, match="times increasing from 0"):
        OracleLQRAgent([(1.0, 100.0)])


@pytest.mark.slow
def test_the_oracle_ceiling_is_reported_beside_the_gain() -> None:
    agent = MRACAgent()
    scenario = scenario_with_episodes(get_scenario("mass-sweep"), 1)
    gain = adaptation_gain(agent, {"mass-sweep": run_scenario(agent, scenario)})
    assert gain is not None and gain["oracle_summary"] is not None
    conds = {c["condition"]: c for c in gain["conditions"]}
    nominal = conds["step m=100 kg"]
    assert nominal["J_oracle"] == pytest.approx(nominal["J_frozen"], rel=1e-9)  # the nominal oracle is the LQR
    assert conds["step m=160 kg"]["oracle_gain"] > 1.0  # the heavy rider's own LQR does better on the step
    lines = adaptation_markdown([{"agent": "mrac", "adaptation": gain}])
    assert any("oracle gain" in line for line in lines)
