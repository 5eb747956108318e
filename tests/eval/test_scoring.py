"""MRAC-relative scores: exact 1.0 for MRAC, ratios, geometric mean, paired intervals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eval.leaderboard import run_leaderboard
from eval.scoring import compare, score_agent


def test_mrac_against_itself_scores_exactly_one() -> None:
    board = run_leaderboard(["mrac"], ["step", "push"], episodes=2, frequency=False, progress=False)
    (row,) = board.document["rows"]
    assert row["agent"] == "mrac"
    assert row["score"] == 1.0 and row["score_ci"] == [1.0, 1.0]
    for name in ("step", "push"):
        assert row["scenarios"][name]["score"] == 1.0
        assert row["scenarios"][name]["score_ci"] == [1.0, 1.0]


def _one(costs: np.ndarray) -> dict[str, np.ndarray]:
    return {"c": costs}


def test_score_is_the_cost_ratio_and_the_overall_is_the_geometric_mean() -> None:
    rng = np.random.default_rng(3)
    ref = {"a": _one(rng.uniform(1, 2, 6)), "b": _one(rng.uniform(1, 2, 6)), "c": _one(rng.uniform(1, 2, 6))}
    agent = {"a": _one(ref["a"]["c"] / 2.0), "b": _one(ref["b"]["c"] * 4.0), "c": None}
    r = score_agent(agent, ref)
    assert r.per_scenario["a"][0] == pytest.approx(2.0)
    assert r.per_scenario["b"][0] == pytest.approx(0.25)
    assert "c" not in r.per_scenario and r.scored == ("a", "b")
    assert r.overall is not None and r.overall[0] == pytest.approx(math.sqrt(2.0 * 0.25))
    # A uniform cost ratio is the same in every bootstrap resample: a zero-width interval.
    assert r.per_scenario["a"][1] == pytest.approx(2.0) and r.per_scenario["a"][2] == pytest.approx(2.0)


def test_a_scenario_score_is_the_geometric_mean_of_its_condition_ratios_not_a_pooled_ratio() -> None:
    # One expensive condition (a fast sine: J 30 vs 3) must not decide the scenario.
    ref = {"sine": {"slow": np.array([1.0, 1.2, 0.8]), "fast": np.array([3.0, 3.3, 2.7])}}
    agent = {"sine": {"slow": np.array([2.0, 2.4, 1.6]), "fast": np.array([0.3, 0.33, 0.27])}}
    r = score_agent(agent, ref)
    assert r.per_condition["sine"] == pytest.approx({"slow": 0.5, "fast": 10.0})
    assert r.per_scenario["sine"][0] == pytest.approx(math.sqrt(0.5 * 10.0))
    pooled = (1.0 + 1.2 + 0.8 + 3.0 + 3.3 + 2.7) / (2.0 + 2.4 + 1.6 + 0.3 + 0.33 + 0.27)
    assert pooled == pytest.approx(1.739, abs=1e-3) and r.per_scenario["sine"][0] == pytest.approx(2.236, abs=1e-3)


def test_noisy_costs_give_an_interval_around_the_score() -> None:
    rng = np.random.default_rng(5)
    ref = {"s": {"x": rng.uniform(1, 3, 12), "y": rng.uniform(1, 3, 12)}}
    agent = {"s": {"x": rng.uniform(1, 3, 12), "y": rng.uniform(1, 3, 12)}}
    score, lo, hi = score_agent(agent, ref).per_scenario["s"]
    assert lo < score < hi


def test_paired_comparison_resolves_a_consistent_difference_and_not_noise() -> None:
    rng = np.random.default_rng(11)
    ref = {"s": {"x": rng.uniform(1, 3, 32)}}
    better = score_agent({"s": {"x": ref["s"]["x"] * rng.uniform(0.75, 0.85, 32)}}, ref)  # 20 % cheaper, every seed
    noisy = score_agent({"s": {"x": ref["s"]["x"] * rng.uniform(0.5, 1.5, 32)}}, ref)
    c = compare(better, score_agent(ref, ref))
    assert c is not None and c[1] > 1.0
    c2 = compare(score_agent(ref, ref), noisy)
    assert c2 is not None and c2[1] < 1.0 < c2[2]


def test_mismatched_episodes_or_conditions_are_an_error() -> None:
    with pytest.raises(ValueError, match="same"):
        score_agent({"s": _one(np.ones(3))}, {"s": _one(np.ones(4))})
    with pytest.raises(ValueError, match="same"):
        score_agent({"s": {"a": np.ones(3)}}, {"s": {"b": np.ones(3)}})
    with pytest.raises(ValueError, match="finite and > 0"):
        score_agent({"s": _one(np.array([1.0, 0.0]))}, {"s": _one(np.ones(2))})
