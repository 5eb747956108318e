"""The board measures tracking: controllers that ignore the reference score low, one that does nothing ranks last."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from baselines import LQRAgent, PIDAgent
from baselines.sanity import BalanceOnlyAgent, ZeroForceAgent
from eval.leaderboard import run_leaderboard
from eval.registry import SANITY_AGENTS, agent_names, make_agent
from eval.runner import ScenarioRun, run_batch
from eval.scenarios import DEFAULT_SCENARIOS, SCENARIOS, get_scenario, scenario_with_episodes
from eval.scoring import score_agent

#: The bar: ignoring the reference may earn at most half of MRAC's score on a scenario whose reference moves.
BAR = 0.5


class ReferenceBlind:
    """Wraps a state-feedback agent and hides the reference from it (r = ṙ = 0): balances, never tracks.

    Not registered: it stands for *any* reference-ignoring controller a submitter could bring.
    """

    env_id = "Segway-v0"

    def __init__(self, inner: Any, name: str) -> None:
        self.inner = inner
        self.name = name

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> Any:
        obs = np.array(observation, dtype=np.float32, copy=True)
        obs[..., 4:6] = 0.0
        return self.inner.predict(obs, state, episode_start, deterministic)


class BangBang:
    """Always the full force, in the direction the LQR's force points: saturates every period.

    Not registered: the probe for an agent that buys its score with the actuator (it does track, by
    chattering along the LQR's switching line).
    """

    env_id = "Segway-v0"
    name = "bang-bang"

    def __init__(self) -> None:
        self.inner = LQRAgent()

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> Any:
        action, state = self.inner.predict(observation, state, episode_start, deterministic)
        return np.sign(action).astype(np.float32), state


def _scores(agents: list[Any], scenarios: list[Any]) -> list[dict[str, float]]:
    runs = run_batch([make_agent("mrac"), *agents], scenarios)
    costs = [{k: (v.condition_costs if isinstance(v, ScenarioRun) else None) for k, v in r.items()} for r in runs]
    return [{k: v[0] for k, v in score_agent(c, costs[0]).per_scenario.items()} for c in costs[1:]]


def test_sanity_agents_are_registered_and_marked() -> None:
    assert set(SANITY_AGENTS) <= set(agent_names())
    assert isinstance(make_agent("balance-only"), BalanceOnlyAgent)
    assert isinstance(make_agent("zero-force"), ZeroForceAgent)
    # balance-only uses the LQR's own state gain and nothing of the reference.
    lqr, bal = LQRAgent(), BalanceOnlyAgent()
    np.testing.assert_allclose(bal.gain[0, :4], -lqr.K[0] / lqr.max_force)
    assert np.all(bal.gain[0, 4:] == 0.0)


@pytest.mark.slow
def test_reference_ignoring_controllers_score_at_most_half_of_mrac_on_every_moving_reference() -> None:
    moving = [SCENARIOS[n] for n in DEFAULT_SCENARIOS if SCENARIOS[n].moving_reference]
    assert {"step", "sine", "square", "mass-sweep", "mass-step", "heavy-step"} <= {s.name for s in moving}
    blind_lqr = ReferenceBlind(LQRAgent(Q=np.diag([10.0, 1.0, 1.0, 0.1])), "blind-stiff-lqr")
    blind_pid = ReferenceBlind(PIDAgent(), "blind-pid")
    scores = _scores([make_agent("balance-only"), blind_lqr, blind_pid], moving)
    for name, per in zip(["balance-only", blind_lqr.name, blind_pid.name], scores, strict=True):
        for scen in moving:
            assert per[scen.name] <= BAR, f"{name} ignores r yet scores {per[scen.name]:.3f} on {scen.name}"


@pytest.mark.slow
def test_balance_only_scores_at_most_half_on_the_rigid_body_world_too() -> None:
    # rough-terrain is left out on purpose: one fall decides it. With version 1's MRAC (1 fall in 32
    # seeds) balance-only scored 0.67 there; with today's (no fall) 0.291 (both measured 2026-12-16).
    # It is opt-in and the README says so.
    world = scenario_with_episodes(get_scenario("rigid-body"), 4)
    (per,) = _scores([make_agent("balance-only")], [world])
    assert per[world.name] <= BAR, f"balance-only scores {per[world.name]:.3f} on {world.name}"


@pytest.mark.slow
def test_saturating_every_period_scores_low_everywhere() -> None:
    """Measured on these 2 seeds: 0.008–0.061 on nine default scenarios, 0.21 on saturation (175 N caps what it pays).

    ``heavy-step`` shares saturation's looser bar: on a 2.1–2.3 m step for a 150–160 kg rider the
    normaliser's own cost is about seven times the 1 m step's, so the fixed effort cost of full force
    (4 per s) weighs less against it (0.22 on these seeds, with the MRAC of the classical-references
    issue).
    """
    # tilt-edge is left out: it holds r = 0 from tilts where full force is what stops the rider
    # (eval.plant_limits), so saturating is no cheat there. Every scenario whose reference moves is in.
    scenarios = [scenario_with_episodes(SCENARIOS[n], 2) for n in DEFAULT_SCENARIOS if n != "tilt-edge"]
    assert {n for n in DEFAULT_SCENARIOS if SCENARIOS[n].moving_reference} <= {s.name for s in scenarios}
    (per,) = _scores([BangBang()], scenarios)
    looser = {"saturation", "heavy-step"}
    for name, score in per.items():
        assert score <= (0.3 if name in looser else 0.1), f"bang-bang scores {score:.3f} on {name}"


def test_zero_force_ranks_last() -> None:
    scen = [scenario_with_episodes(get_scenario(n), 2) for n in ("step", "push", "tilt")]
    board = run_leaderboard(["pid", "balance-only", "zero-force"], scen, frequency=False, progress=False)
    rows = board.document["rows"]
    assert rows[-1]["agent"] == "zero-force" and rows[-1]["sanity"]
    assert all(r["scenarios"][s.name]["fall_rate"] == 1.0 for r in rows[-1:] for s in scen)
    assert {r["agent"]: r["sanity"] for r in rows} == {
        "pid": False,
        "mrac": False,
        "balance-only": True,
        "zero-force": True,
    }
