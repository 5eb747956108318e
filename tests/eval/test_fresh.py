"""Fresh seeds: drawn at run time, disjoint from the published ones, recorded, replayable, on the board."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from eval.cli import leaderboard_main
from eval.fresh import FRESH_SEED_MIN, default_fresh_episodes, fresh_scenario, fresh_seeds
from eval.leaderboard import run_leaderboard
from eval.scenarios import SCENARIO_NAMES, SCENARIOS, get_scenario, scenario_with_episodes


def test_fresh_seeds_are_distinct_above_every_published_seed_and_fixed_by_the_entropy() -> None:
    published = max(e.seed for s in SCENARIOS.values() for e in s.episodes)
    seeds = fresh_seeds(2**62 + 5, "push", 64)
    assert len(set(seeds)) == 64 and min(seeds) >= FRESH_SEED_MIN > max(published, 10_000_000)
    assert fresh_seeds(2**62 + 5, "push", 64) == seeds
    assert set(fresh_seeds(2**62 + 6, "push", 64)).isdisjoint(seeds)
    assert set(fresh_seeds(2**62 + 5, "step", 64)).isdisjoint(seeds)


def test_a_fresh_scenario_is_the_same_task_on_other_seeds() -> None:
    sine = get_scenario("sine")
    fresh = fresh_scenario(sine, (FRESH_SEED_MIN, FRESH_SEED_MIN + 9))
    assert fresh.conditions == sine.conditions and fresh.version == sine.version
    assert [e.seed for e in fresh.episodes] == [FRESH_SEED_MIN, FRESH_SEED_MIN + 9] * len(sine.conditions)
    first = {e.condition: e for e in reversed(sine.episodes)}
    assert all(e.reference == first[e.condition].reference for e in fresh.episodes)
    with pytest.raises(ValueError, match="FRESH_SEED_MIN"):
        fresh_scenario(sine, (5,))


def test_default_fresh_count_is_a_quarter_of_the_published_one_at_least_two() -> None:
    counts = {n: default_fresh_episodes(SCENARIOS[n]) for n in ("push", "step", "sine", "mass-sweep")}
    assert counts == {"push": 64, "step": 8, "sine": 3, "mass-sweep": 2}


def test_the_board_scores_every_row_on_fresh_seeds_and_records_the_draw() -> None:
    scen = [scenario_with_episodes(get_scenario(n), 2) for n in ("step", "tilt-edge")]
    boards = [
        run_leaderboard(["lqr"], scen, frequency=False, progress=False, fresh_seeds=2, fresh_entropy=7)
        for _ in range(2)
    ]
    doc = boards[0].document
    record = doc["manifest"]["fresh_seeds"]
    assert record["entropy"] == 7 and record["source"] == "given"
    assert record["scenarios"]["step"]["seeds"] == list(fresh_seeds(7, "step", 2))
    for row in doc["rows"]:
        assert row["fresh"]["score"] is not None
        assert set(row["fresh"]["scenarios"]) == {"step", "tilt-edge"}
        assert row["fresh"]["scenarios"]["tilt-edge"]["episodes"] == 2 * 4
    # Replaying the recorded entropy gives the same fresh scores.
    again = {r["agent"]: r["fresh"] for r in boards[1].document["rows"]}
    assert {r["agent"]: r["fresh"] for r in doc["rows"]} == again
    # Without fresh seeds the rows carry none and the manifest says so.
    plain = run_leaderboard(["lqr"], scen[:1], frequency=False, progress=False)
    assert plain.document["manifest"]["fresh_seeds"] is None and "fresh" not in plain.document["rows"][0]
    with pytest.raises(ValueError, match="fresh_seeds"):
        run_leaderboard(["lqr"], scen[:1], frequency=False, progress=False, fresh_seeds=-1)


@pytest.mark.slow
def test_the_cli_runs_fresh_seeds_by_default(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert "step" in SCENARIO_NAMES
    out = tmp_path / "board"
    code = leaderboard_main(
        ["--out", str(out), "--agents", "lqr", "--scenarios", "step", "--episodes", "1", "--no-plots",
         "--no-frequency", "--quiet"]
    )  # fmt: skip
    assert code == 0
    doc = json.loads((out / "leaderboard.json").read_text())
    assert doc["manifest"]["fresh_seeds"]["scenarios"]["step"]["episodes_per_condition"] == 2
    assert "fresh seeds" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        leaderboard_main(["--out", str(out), "--fresh-seeds", "-1"])
    assert "--fresh-seeds must be an integer >= 0, got -1" in capsys.readouterr().err
