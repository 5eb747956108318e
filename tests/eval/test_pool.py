"""The board's worker processes (eval.pool) give exactly the serial results."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from eval.leaderboard import run_leaderboard, write_board
from eval.pool import executor
from eval.scenarios import get_scenario, scenario_with_episodes


@pytest.mark.slow
def test_parallel_board_equals_the_serial_board(tmp_path: Path) -> None:
    scen = [
        dataclasses.replace(scenario_with_episodes(get_scenario(n), 1), duration=3.0) for n in ("step", "mass-sweep")
    ]
    serial = run_leaderboard(["lqr", "pid"], scen, progress=False, workers=0)
    parallel = run_leaderboard(["lqr", "pid"], scen, progress=False, workers=2)
    assert parallel.document["rows"] == serial.document["rows"]
    for a, b in zip(serial.agents, parallel.agents, strict=True):
        assert a.name == b.name and a.frequency is not None and b.frequency is not None
        assert a.frequency.summary() == b.frequency.summary()
        for p, q in zip(a.frequency.points, b.frequency.points, strict=True):
            assert p.magnitude_x is not None and q.magnitude_x is not None
            np.testing.assert_array_equal(p.magnitude_x, q.magnitude_x)
            np.testing.assert_array_equal(p.phase_theta, q.phase_theta)  # type: ignore[arg-type]
    one, two = tmp_path / "serial", tmp_path / "parallel"
    names_one = [p.name for p in write_board(serial, one, workers=0)]
    names_two = [p.name for p in write_board(parallel, two, workers=2)]
    assert names_one == names_two
    assert {p for p in names_one if p.startswith("bode_")} == {"bode_lqr.png", "bode_pid.png", "bode_mrac.png"}


@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_executor_rejects_a_bad_worker_count(bad: object) -> None:
    with pytest.raises(ValueError, match="workers must be a positive int"):
        executor(bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [-1, 2.0, False])
def test_board_rejects_a_bad_worker_count(bad: object) -> None:
    with pytest.raises(ValueError, match="workers must be an int >= 0"):
        run_leaderboard(["lqr"], ["step"], episodes=1, progress=False, workers=bad)  # type: ignore[arg-type]
