"""The leaderboard end to end (small): files, JSON schema, determinism, atomic writes, CLI errors."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from eval import plots
from eval.atomic import atomic_path, write_text
from eval.cli import eval_main, leaderboard_main
from eval.leaderboard import Board, board_markdown, run_leaderboard, write_board
from eval.scenarios import Scenario, get_scenario, scenario_with_episodes
from eval.schema import LEADERBOARD_SCHEMA

SCENARIOS = ["step", "sine", "mass-sweep"]


def _trimmed() -> list[Scenario]:
    """The three scenarios with one seed per condition and shorter episodes, to keep the test fast."""
    step, sine, sweep = (scenario_with_episodes(get_scenario(n), 1) for n in SCENARIOS)
    return [
        dataclasses.replace(step, duration=5.0),
        dataclasses.replace(sine, duration=10.0, episodes=sine.episodes[1::2]),
        dataclasses.replace(sweep, duration=5.0),
    ]


@pytest.fixture(scope="module")
def board() -> Board:
    return run_leaderboard(["lqr", "kalman-lqr"], _trimmed(), progress=False)


@pytest.fixture(scope="module")
def written(board: Board, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("board")
    write_board(board, out)
    return out


def test_writes_every_file(written: Path) -> None:
    names = {p.name for p in written.iterdir()}
    for f in (
        "LEADERBOARD.md",
        "leaderboard.csv",
        "leaderboard.json",
        "scores.png",
        "step_envelopes.png",
        "mass_sweep.png",
        "bode_lqr.png",
        "bode_kalman-lqr.png",
        "bode_mrac.png",
    ):
        assert f in names
    assert not [n for n in names if n.endswith(".tmp")]
    md = (written / "LEADERBOARD.md").read_text()
    for needle in ("## Manifest", "## Limits", "Segway-v0", "SegwayMeasured-v0", "mass grid", "commit"):
        assert needle in md
    csv_lines = (written / "leaderboard.csv").read_text().splitlines()
    assert csv_lines[0].startswith("agent,kind,env_id,scenario,version,status,score")
    assert len(csv_lines) == 1 + 3 * (1 + len(SCENARIOS))


def test_json_validates_against_the_documented_schema(written: Path) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    doc = json.loads((written / "leaderboard.json").read_text())
    jsonschema.validate(doc, LEADERBOARD_SCHEMA)
    broken = json.loads(json.dumps(doc))
    del broken["rows"][0]["scenarios"]["step"]["J"]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, LEADERBOARD_SCHEMA)


def test_board_contents(board: Board) -> None:
    rows = {r["agent"]: r for r in board.document["rows"]}
    assert set(rows) == {"lqr", "kalman-lqr", "mrac"}
    assert rows["mrac"]["score"] == 1.0
    assert rows["kalman-lqr"]["env_id"] == "SegwayMeasured-v0"
    sweep = rows["lqr"]["scenarios"]["mass-sweep"]["conditions"]
    assert sweep["step m=40 kg"]["in_training_range"] is False and sweep["step m=100 kg"]["in_training_range"] is True
    sine = rows["lqr"]["scenarios"]["sine"]["conditions"]
    assert all(c["amplitude_ratio"] is not None and c["phase_lag"] is not None for c in sine.values())
    masses = rows["lqr"]["frequency"]["masses"]
    assert [m["rider_mass"] for m in masses] == [40.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0]
    assert all(m["stable"] and m["hinf_x"] >= 1.0 - 1e-6 for m in masses)


def _rows(doc: dict[str, Any]) -> str:
    return json.dumps(doc["rows"], sort_keys=True)


@pytest.mark.slow
def test_two_runs_with_the_same_seeds_give_identical_rows() -> None:
    first, again = (
        run_leaderboard(["lqr", "kalman-lqr"], ["push", "noise"], episodes=2, frequency=False, progress=False)
        for _ in range(2)
    )
    assert _rows(again.document) == _rows(first.document)
    assert first.document["manifest"]["scenarios"] == again.document["manifest"]["scenarios"]


def test_an_interrupted_write_leaves_no_half_written_file(tmp_path: Path) -> None:
    target = tmp_path / "leaderboard.json"
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        tmp.write_text('{"half": ')
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []
    write_text(target, "old complete\n")
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        tmp.write_text("new but unfinished")
        raise KeyboardInterrupt
    assert target.read_text() == "old complete\n"
    assert [p.name for p in tmp_path.iterdir()] == ["leaderboard.json"]


@pytest.mark.slow
def test_a_board_interrupted_midway_keeps_only_complete_files(
    board: Board, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupted(*_: Any) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "plot_mass_sweep", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_board(board, tmp_path / "serial", workers=0)
    names = sorted(p.name for p in (tmp_path / "serial").iterdir())
    assert names == ["scores.png", "step_envelopes.png"]  # written whole before the interruption
    # With workers the Bode figures drawn meanwhile may be there too, but only whole PNGs, no tables.
    with pytest.raises(KeyboardInterrupt):
        write_board(board, tmp_path / "parallel", workers=2)
    files = sorted((tmp_path / "parallel").iterdir())
    assert {"scores.png", "step_envelopes.png"} <= {p.name for p in files}
    for p in [*files, *(tmp_path / "serial").iterdir()]:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", p.name


def test_cli_errors_are_helpful(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert eval_main(["--agent", "lqrr", "--scenario", "step", "--out", str(tmp_path)]) == 2
    assert "Did you mean 'lqr'" in capsys.readouterr().err
    assert eval_main(["--agent", "lqr", "--scenario", "stpe", "--out", str(tmp_path)]) == 2
    assert "Did you mean 'step'" in capsys.readouterr().err
    assert leaderboard_main(["--out", str(tmp_path), "--scenarios", "tilt", "nosuch"]) == 2
    assert "unknown scenario 'nosuch'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_segway_eval_runs_one_agent_on_one_scenario(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = eval_main(
        ["--agent", "pid", "--scenario", "tilt", "--episodes", "1", "--out", str(tmp_path), "--no-plots", "--quiet"]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "pid" in out and "mrac" in out
    doc = json.loads((tmp_path / "leaderboard.json").read_text())
    assert {r["agent"] for r in doc["rows"]} == {"pid", "mrac"}
    assert list(doc["rows"][0]["scenarios"]) == ["tilt"]
    assert np.isfinite(doc["rows"][0]["score"])


def test_an_agent_that_cannot_run_a_scenario_shows_na_not_a_number() -> None:
    from eval_test_agents import GainAgent

    class BrokenOnPushes(GainAgent):
        def predict(
            self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
        ) -> Any:
            if np.any(np.abs(np.asarray(observation)[:, 4]) < 1e-9):  # r = 0: the push scenario holds position
                raise RuntimeError("cannot hold position")
            return super().predict(observation, state, episode_start, deterministic)

    agent = BrokenOnPushes(name="fragile")
    warnings: list[str] = []
    board = run_leaderboard([agent], ["step", "push"], episodes=1, frequency=False, progress=False, log=warnings.append)
    row = next(r for r in board.document["rows"] if r["agent"] == "fragile")
    assert row["scenarios"]["push"]["status"] == "n/a" and row["scenarios"]["push"]["score"] is None
    assert "cannot hold position" in row["scenarios"]["push"]["reason"]
    assert row["scenarios"]["step"]["status"] == "ok" and row["scenarios_scored"] == 1
    assert row["score"] == pytest.approx(row["scenarios"]["step"]["score"])
    assert any("fragile failed on push" in w for w in warnings)
    md = board_markdown(board, [])
    assert "n/a" in md


def test_a_board_without_frequency_analysis_says_so_instead_of_na_rows() -> None:
    board = run_leaderboard(["lqr"], ("step",), episodes=1, frequency=False, progress=False)
    text = board_markdown(board, [])
    assert "Not run for this board (`--no-frequency`)." in text
    assert "| agent | source | mass kg |" not in text
