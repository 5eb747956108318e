"""segway-leaderboard / segway-eval exit non-zero, with the reasons, when an agent fails a run."""

from __future__ import annotations

from pathlib import Path

import pytest

from eval.cli import eval_main, leaderboard_main


@pytest.mark.slow
def test_a_failing_agent_makes_the_board_exit_1_with_the_reason(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["--out", str(tmp_path), "--scenarios", "step", "--episodes", "1", "--no-frequency", "--no-plots", "--quiet"]
    code = leaderboard_main([*args, "--agents", "faulty_agents:RaisingAgent", "faulty_agents:NaNAgent", "lqr"])
    err = capsys.readouterr().err
    assert code == 1
    assert "segway-leaderboard: error: raises on step: n/a: RuntimeError: the controller is not initialised" in err
    assert "segway-leaderboard: error: nan on step:" in err and "non-finite actions" in err
    assert "2 run(s) failed and show n/a on the board" in err
    assert (tmp_path / "LEADERBOARD.md").is_file()  # the other agents' board is still written
    assert leaderboard_main([*args, "--agents", "lqr"]) == 0


@pytest.mark.slow
def test_segway_eval_exits_1_for_a_failing_agent(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = eval_main(["--agent", "faulty_agents:RaisingAgent", "--scenario", "step", "--episodes", "1",
                      "--out", str(tmp_path), "--no-plots", "--quiet"])  # fmt: skip
    assert code == 1 and "not initialised" in capsys.readouterr().err
