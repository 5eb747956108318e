"""RECIPE.md's generated tables against the shipped entries' records."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from agents.zoo import ZOO_DIR
from train.recipe import BEGIN, END, main, render_recipe


def test_the_recipe_quotes_the_shipped_records() -> None:
    """A retrained entry with a stale RECIPE.md fails here: run `python -m train.recipe`."""
    assert main(["--check"]) == 0


def _zoo_copy(tmp_path: Path) -> Path:
    zoo = tmp_path / "zoo"
    shutil.copytree(ZOO_DIR / "ppo", zoo / "ppo", ignore=shutil.ignore_patterns("seeds"))
    (zoo / "RECIPE.md").write_text(f"# How\n\nprose\n{BEGIN}\n| old |\n{END}\nafter\n", encoding="utf-8")
    return zoo


def test_check_fails_on_a_stale_block_and_the_rewrite_fixes_it(tmp_path: Path) -> None:
    zoo = _zoo_copy(tmp_path)
    assert main(["--check", "--zoo-dir", str(zoo)]) == 1
    assert main(["--zoo-dir", str(zoo)]) == 0
    text = (zoo / "RECIPE.md").read_text(encoding="utf-8")
    assert text.startswith("# How\n\nprose\n") and text.endswith(f"{END}\nafter\n") and "| old |" not in text
    assert main(["--check", "--zoo-dir", str(zoo)]) == 0


def test_the_runs_table_has_one_row_per_seed_and_marks_the_shipped_one(tmp_path: Path) -> None:
    zoo = _zoo_copy(tmp_path)
    seeds = json.loads((zoo / "ppo" / "seeds.json").read_text(encoding="utf-8"))
    text = render_recipe(f"{BEGIN}\n{END}\n", zoo)
    runs = text.split("### `ppo`: runs")[1].split("\n\n")[1].splitlines()[2:]
    assert len(runs) == len(seeds["seeds"])
    assert [row.startswith("| **") for row in runs].count(True) == 1
    shipped = next(row for row in runs if row.startswith("| **"))
    assert seeds["shipped"].removeprefix("seed ") in shipped


def test_missing_markers_are_named(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="recipe:begin"):
        render_recipe("no block", tmp_path)
    (tmp_path / "RECIPE.md").write_text("no block\n", encoding="utf-8")
    assert main(["--zoo-dir", str(tmp_path)]) == 2


def test_the_runs_table_shows_the_spread_over_the_scored_checkpoints(tmp_path: Path) -> None:
    zoo = _zoo_copy(tmp_path)
    path = zoo / "ppo" / "seeds.json"
    seeds = json.loads(path.read_text(encoding="utf-8"))
    first, *rest = seeds["seeds"]
    seeds["seeds"][first]["scored_checkpoints"] = [
        {"timesteps": 100, "mean_return": 850.25, "fall_rate": 0.1},
        {"timesteps": 200, "mean_return": 612.0, "fall_rate": 0.35},
    ]
    for key in rest:
        seeds["seeds"][key].pop("scored_checkpoints", None)
    path.write_text(json.dumps(seeds), encoding="utf-8")
    runs = render_recipe(f"{BEGIN}\n{END}\n", zoo).split("### `ppo`: runs")[1].split("\n\n")[1].splitlines()[2:]
    assert "| 612.0 – 850.2 of 2 (35 %) |" in runs[0]
    assert all("| n/a |" in row for row in runs[1:])
