"""The training-budget column: run.json's steps and CPU time reach the board's row and its Markdown."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

import eval.markdown_cells
from agents.budget import training_budget
from agents.linear_policy import LinearPolicyAgent
from eval.leaderboard import board_markdown, run_leaderboard
from eval.schema import LEADERBOARD_SCHEMA


def test_training_budget_reads_steps_and_cpu_time() -> None:
    assert training_budget({"timesteps": 600_000, "cpu_seconds": 300.0, "wall_seconds": 900.0}) == {
        "env_steps": 600_000.0,
        "cpu_minutes": 5.0,
        "steps_per_second": 2000.0,
    }
    assert training_budget({"timesteps": 1000, "wall_seconds": 60.0})["cpu_minutes"] == 1.0  # type: ignore[index]
    assert training_budget({"timesteps": 1000}) == {"env_steps": 1000.0}
    assert training_budget({"algo": "ppo"}) is None
    assert training_budget({"timesteps": True}) is None


def test_the_board_shows_a_learned_rows_budget_and_a_dash_for_the_others() -> None:
    agent = LinearPolicyAgent(np.array([0.8, 1.0, 9.0, 2.0, 0.0, 0.0]), np.ones(6), name="budgeted")
    agent.training_budget = {"env_steps": 2.5e5, "cpu_minutes": 3.25, "steps_per_second": 1282.1}
    board = run_leaderboard([agent], ("step",), episodes=1, frequency=False, progress=False)
    rows = {r["agent"]: r for r in board.document["rows"]}
    assert rows["budgeted"]["training"]["env_steps"] == pytest.approx(2.5e5)
    assert "training" not in rows["mrac"]
    import jsonschema

    jsonschema.validate(board.document, LEADERBOARD_SCHEMA)
    lines = board_markdown(board, []).splitlines()
    assert "training budget" in lines[lines.index("## Overall") + 2]
    assert any("budgeted" in line and "2.5e5 steps, 3.2 CPU-min" in line for line in lines)
    assert any("| mrac |" in line and "| — |" in line for line in lines)


def test_markdown_docstring_examples() -> None:
    result = doctest.testmod(eval.markdown_cells)
    assert result.attempted > 0 and result.failed == 0
