"""MRAC-relative scores: exact 1.0 for MRAC, ratios, geometric mean, paired intervals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eval.leaderboard import run_leaderboard
from eval.scoring import score_agent


def test_mrac_against_itself_scores_exactly_one() -> None:
    board = run_leaderboard(["mrac"], ["step", "push"], episodes=2, frequency=False, progress=False)
    (row,) = board.document["rows"]
    assert row["agent"] == "mrac"
    assert row["score"] == 1.0 and row["score_ci"] == [1.0, 1.0]
    for name in ("step", "push"):
        assert row["scenarios"][name]["score"] == 1.0
        assert row["scenarios"][name]["score_ci"] == [1.0, 1.0]


def test_score_is_the_cost_ratio_and_the_overall_is_the_geometric_mean() -> None:
    rng = np.random.default_rng(3)
    ref = {"a": rng.uniform(1, 2, 6), "b": rng.uniform(1, 2, 6), "c": rng.uniform(1, 2, 6)}
    agent = {"a": ref["a"] / 2.0, "b": ref["b"] * 4.0, "c": None}
    r = score_agent(agent, ref)
    assert r.per_scenario["a"][0] == pytest.approx(2.0)
    assert r.per_scenario["b"][0] == pytest.approx(0.25)
    assert "c" not in r.per_scenario and r.scored == ("a", "b")
    assert r.overall is not None and r.overall[0] == pytest.approx(math.sqrt(2.0 * 0.25))
    # A uniform cost ratio is the same in every bootstrap resample: a zero-width interval.
    assert r.per_scenario["a"][1] == pytest.approx(2.0) and r.per_scenario["a"][2] == pytest.approx(2.0)


def test_noisy_costs_give_an_interval_around_the_score() -> None:
    rng = np.random.default_rng(5)
    ref = {"s": rng.uniform(1, 3, 12)}
    agent = {"s": rng.uniform(1, 3, 12)}
    score, lo, hi = score_agent(agent, ref).per_scenario["s"]
    assert lo < score < hi


def test_mismatched_episode_counts_are_an_error() -> None:
    with pytest.raises(ValueError, match="same episodes"):
        score_agent({"s": np.ones(3)}, {"s": np.ones(4)})
    with pytest.raises(ValueError, match="finite and > 0"):
        score_agent({"s": np.array([1.0, 0.0])}, {"s": np.ones(2)})
