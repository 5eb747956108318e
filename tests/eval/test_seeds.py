"""eval.seeds: a multi-seed recipe's other seeds are scored on the board's episodes, beside the shipped seed."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import trim_mean

from agents.linear_policy import LinearPolicyAgent
from eval.leaderboard import board_markdown, run_leaderboard
from eval.schema import LEADERBOARD_SCHEMA
from eval.scoring import ScoreResult
from eval.seeds import iqm, seed_spread, seed_variants


def _result(scores: dict[str, float]) -> ScoreResult:
    overall = float(np.exp(np.mean(np.log(list(scores.values())))))
    return ScoreResult(
        {k: (v, v * 0.9, v * 1.1) for k, v in scores.items()}, {}, (overall, overall, overall), tuple(scores)
    )


def test_iqm_drops_the_outer_quartiles() -> None:
    assert iqm(np.array([0.0, 1.0, 2.0, 3.0, 100.0, 4.0, 5.0, 6.0])) == pytest.approx(3.5)
    assert iqm(np.arange(12.0)) == pytest.approx(trim_mean(np.arange(12.0), 0.25))


def test_spread_uses_the_common_scenarios_and_brackets_the_iqm() -> None:
    shipped = _result({"a": 1.0, "b": 2.0, "c": 0.5})
    others = {"seed 1": _result({"a": 0.5, "b": 1.0, "c": 0.25}), "seed 2": _result({"a": 2.0, "b": 4.0})}
    doc = seed_spread("seed 0", shipped, others)
    assert doc is not None and doc["n_seeds"] == 3 and doc["scenarios"] == ["a", "b"]  # c: not every seed ran it
    assert doc["iqm"] == pytest.approx(iqm(np.array([1.0, 2.0, 0.5, 1.0, 2.0, 4.0])))
    lo, hi = doc["iqm_ci"]
    assert 0.5 <= lo <= doc["iqm"] <= hi <= 4.0
    assert doc["range"] == [pytest.approx(min(r.overall[0] for r in [shipped, *others.values()])),  # type: ignore[index]
                            pytest.approx(max(r.overall[0] for r in [shipped, *others.values()]))]  # type: ignore[index]  # fmt: skip
    assert seed_spread("seed 0", ScoreResult({}, {}, None, ()), others) is None


def test_seed_variants_must_be_a_mapping() -> None:
    class Bad:
        seed_variants = ("seed 1",)

    with pytest.raises(TypeError, match="seed_variants"):
        seed_variants(Bad())
    assert seed_variants(object()) == {}


@pytest.mark.slow
def test_the_board_scores_every_seed_on_the_same_episodes() -> None:
    # Two linear policies: the LQR-like one and a slower one; the slower one is the "other seed".
    weights = np.array([0.8, 1.0, 9.0, 2.0, 0.0, 0.0])
    shipped = LinearPolicyAgent(weights, np.ones(6), name="two-seed")
    shipped.seed_label = "seed 0"
    shipped.seed_variants = {"seed 1": LinearPolicyAgent(weights * 0.6, np.ones(6), name="two-seed (seed 1)")}
    board = run_leaderboard([shipped], ("step", "push"), episodes=2, frequency=False, progress=False)
    row = next(r for r in board.document["rows"] if r["agent"] == "two-seed")
    assert [r["agent"] for r in board.document["rows"]].count("two-seed (seed 1)") == 0  # scored, not ranked
    spread = row["seeds"]
    assert spread["shipped"] == "seed 0" and set(spread["seeds"]) == {"seed 0", "seed 1"}
    assert spread["seeds"]["seed 0"]["score"] == pytest.approx(row["score"])
    assert spread["seeds"]["seed 1"]["score"] != pytest.approx(row["score"])
    import jsonschema

    jsonschema.validate(board.document, LEADERBOARD_SCHEMA)
    text = board_markdown(board, [])
    assert "## Spread over training seeds" in text and "2 seeds: " in text
