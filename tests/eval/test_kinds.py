"""Each row's kind, from one table, and the board's best-learned-vs-best-classical line."""

from __future__ import annotations

import csv
import io
import json
from typing import Any

import numpy as np
import pytest

from agents.zoo import zoo_names
from baselines import LQRAgent
from eval.leaderboard import DEFAULT_AGENTS, board_csv, board_markdown, run_leaderboard
from eval.rare import PRECISION, half_width, rare_event_table
from eval.registry import KINDS, SANITY_AGENTS, UNSPECIFIED, agent_kind, agent_names, register_agent
from eval.scenarios import get_scenario, scenario_with_episodes
from eval.schema import LEADERBOARD_SCHEMA
from eval.scoring import ScoreResult
from eval.versus import learned_vs_classical


class Pretend:
    """The LQR under another name and a declared kind (what a submitted learned policy looks like to the board)."""

    env_id = "Segway-v0"

    def __init__(self, name: str, kind: Any = "learned", gain: float = 1.0) -> None:
        self.name, self.kind, self.inner = name, kind, LQRAgent(Q=np.diag([gain, 0.1, 1.0, 0.1]))

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> Any:
        return self.inner.predict(observation, state, episode_start, deterministic)


def test_every_registered_agent_has_a_kind_from_one_table() -> None:
    shipped = [*DEFAULT_AGENTS, *zoo_names()]  # other tests register agents of their own in this process
    assert set(shipped) <= set(agent_names())
    kinds = {n: agent_kind(n, None) for n in shipped}
    assert set(kinds.values()) <= set(KINDS)
    assert {n for n, k in kinds.items() if k == "sanity"} == set(SANITY_AGENTS) == {"balance-only", "zero-force"}
    assert kinds["lqr"] == kinds["mrac"] == kinds["mpc"] == "classical"
    zoo = [n for n in agent_names() if n.startswith(("ppo", "sac", "ars"))]
    assert zoo and all(kinds[n] in ("learned", "hybrid") for n in zoo)


def test_objects_declare_their_kind_or_are_unspecified() -> None:
    assert agent_kind(Pretend("x", "hybrid"), Pretend("x", "hybrid")) == "hybrid"
    assert agent_kind(LQRAgent(), LQRAgent()) == UNSPECIFIED
    with pytest.raises(ValueError, match=r"kind must be one of .* got 'clever'"):
        agent_kind(Pretend("x", "clever"), Pretend("x", "clever"))
    register_agent("kind-test", lambda: Pretend("kind-test"), kind="hybrid")
    assert agent_kind("kind-test", None) == "hybrid"
    register_agent("kind-test", lambda: Pretend("kind-test", kind=None), overwrite=True)
    assert agent_kind("kind-test", Pretend("kind-test", kind=None)) == UNSPECIFIED
    with pytest.raises(ValueError, match="kind must be one of"):
        register_agent("kind-test-2", lambda: None, kind="wizard")


def _result(score: float) -> ScoreResult:
    boot = np.log(score) + np.linspace(-0.01, 0.01, 50)
    return ScoreResult(
        {"s": (score, score * 0.99, score * 1.01)}, {}, (score, score, score), ("s",), {"s": boot, "overall": boot}
    )


def test_best_learned_against_best_classical_picks_the_best_of_each_kind() -> None:
    rows = [
        {"agent": a, "kind": k, "score": v, "scenarios": {"s": {"score": v}}}
        for a, k, v in (("l1", "learned", 0.5), ("l2", "learned", 1.5), ("c1", "classical", 1.2), ("z", "sanity", 9))
    ]
    scores = {r["agent"]: _result(r["score"]) for r in rows}
    out = learned_vs_classical(rows, scores, ["overall", "s"])
    assert out["overall"]["learned"] == "l2" and out["overall"]["classical"] == "c1"
    assert out["overall"]["ratio"] == pytest.approx(1.25) and out["s"]["resolved"]
    assert learned_vs_classical(rows[2:], scores, ["overall"]) == {}


def test_the_rare_event_rule_flags_a_wide_normaliser() -> None:
    steady = {"c": np.full(32, 1.5)}
    lottery = {"c": np.r_[np.full(30, 1.5), 100.0, 100.0]}
    assert half_width("s", steady) == pytest.approx(0.0, abs=1e-12)
    assert half_width("s", lottery) > PRECISION
    table = rare_event_table({"a": (steady, 0.0), "b": (lottery, 2 / 32)}, {"a": ({"c": lottery["c"][-8:]}, 0.25)})
    assert not table["a"]["holds"] and "fresh" in table["a"] and not table["b"]["holds"]
    assert table["b"]["published"]["episodes_per_condition"] == 32


def test_kind_and_the_headline_reach_every_file() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    scen = [scenario_with_episodes(get_scenario("step"), 2)]
    board = run_leaderboard(
        ["lqr", Pretend("stiff", gain=10.0), "zero-force"], scen, frequency=False, progress=False, fresh_seeds=2
    )
    doc = board.document
    jsonschema.validate(json.loads(json.dumps(doc)), LEADERBOARD_SCHEMA)
    kinds = {r["agent"]: r["kind"] for r in doc["rows"]}
    assert kinds == {"lqr": "classical", "stiff": "learned", "zero-force": "sanity", "mrac": "classical"}
    assert all(r["sanity"] == (r["kind"] == "sanity") for r in doc["rows"])
    head = doc["learned_vs_classical"]["overall"]
    assert head["learned"] == "stiff" and head["classical"] in ("lqr", "mrac")
    rows = list(csv.DictReader(io.StringIO(board_csv(doc))))
    assert {r["agent"]: r["kind"] for r in rows} == kinds and all(r["fresh_score"] for r in rows)
    md = board_markdown(board, [])
    assert "## Best learned vs best classical" in md and "- overall: stiff / " in md
    assert "| 1 | " in md and " | classical | " in md and "## Fresh seeds" in md and "## Rare events" in md
