"""The README's generated headline table against the shipped board."""

from __future__ import annotations

import json

import pytest

from eval.headline import BEGIN, END, ROOT, headline_table, main, render_readme


def test_the_readme_quotes_the_shipped_board() -> None:
    """A regenerated board with a stale README fails here: run `make docs`."""
    assert main(["--check"]) == 0


def test_the_table_has_every_row_of_the_board_in_order() -> None:
    board = json.loads((ROOT / "leaderboard" / "leaderboard.json").read_text(encoding="utf-8"))
    lines = headline_table(board).splitlines()[2:]
    assert [line.split("|")[2].strip().strip("`") for line in lines] == [row["agent"] for row in board["rows"]]


def test_check_fails_on_a_stale_block(tmp_path) -> None:  # type: ignore[no-untyped-def]
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{BEGIN}\n| old |\n{END}\nrest\n", encoding="utf-8")
    board = ROOT / "leaderboard" / "leaderboard.json"
    assert main(["--check", "--readme", str(readme), "--board", str(board)]) == 1
    assert main(["--readme", str(readme), "--board", str(board)]) == 0
    text = readme.read_text(encoding="utf-8")
    assert text.startswith("intro\n") and text.endswith("rest\n") and "| old |" not in text
    assert main(["--check", "--readme", str(readme), "--board", str(board)]) == 0


def test_missing_markers_are_named() -> None:
    with pytest.raises(ValueError, match="headline:begin"):
        render_readme("no block here", {"rows": []})
