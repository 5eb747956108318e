"""Every console script checks its output folder before any work (and its integer options as it parses them)."""

from __future__ import annotations

import doctest
import errno
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import eval.cli_checks
from eval.cli_checks import OutputPathError, int_option, prepare_output_dir


def test_docstring_examples() -> None:
    result = doctest.testmod(eval.cli_checks, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_creates_missing_folders_and_leaves_no_probe(tmp_path: Path) -> None:
    out = prepare_output_dir(tmp_path / "a" / "b")
    assert out.is_dir() and not list(out.iterdir())


def test_a_file_and_a_path_below_a_file_are_refused(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputPathError, match=r"--out '.*file' is a file, not a folder"):
        prepare_output_dir(tmp_path / "file")
    with pytest.raises(OutputPathError, match=r"--out '.*run': '.*file' is a file, so no folder can be created"):
        prepare_output_dir(tmp_path / "file" / "deeper" / "run", option="--out")
    assert isinstance(OutputPathError("x"), ValueError)


def _read_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """Simulate a read-only folder (the tests run as root, whom chmod does not stop)."""

    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)


def test_unwritable_folder_is_refused_and_what_the_check_created_is_removed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _read_only(monkeypatch)
    with pytest.raises(OutputPathError, match=r"--out '.*new' is not writable \(Permission denied\)"):
        prepare_output_dir(tmp_path / "new" / "new")
    assert not (tmp_path / "new").exists()


def test_int_option_names_option_constraint_and_value() -> None:
    import argparse

    parse = int_option("--episodes", 1)
    assert parse("3") == 3
    with pytest.raises(argparse.ArgumentTypeError, match=r"--episodes must be an integer >= 1, got 0"):
        parse("0")
    with pytest.raises(argparse.ArgumentTypeError, match=r"--episodes must be an integer >= 1, got '1.5'"):
        parse("1.5")


def _clis() -> dict[str, tuple[Callable[[list[str]], int], str, str, list[str]]]:
    """Entry point, module and attribute of the work it must not start, extra arguments."""
    import eval.cli
    import paper.reproduce

    return {
        "segway-leaderboard": (eval.cli.leaderboard_main, "eval.cli", "run_leaderboard", ["--quiet"]),
        "segway-eval": (eval.cli.eval_main, "eval.cli", "run_leaderboard", ["--agent", "lqr", "--scenario", "step"]),
        "segway-paper": (paper.reproduce.main, "paper.reproduce", "reproduce", []),
    }


def _run(name: str, out: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    import importlib

    main, module, attr, extra = _clis()[name]
    started: list[str] = []
    monkeypatch.setattr(importlib.import_module(module), attr, lambda *a, **k: started.append(attr))
    try:
        rc = main([*extra, "--out", str(out)])
    except SystemExit as exc:  # segway-paper exits through argparse
        rc = int(exc.code or 0)
    assert not started, f"{name} started {attr} before checking --out"
    return rc, capsys.readouterr().err


@pytest.mark.parametrize("name", ["segway-leaderboard", "segway-eval", "segway-paper"])
def test_cli_refuses_a_path_below_a_file_before_any_work(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("x")
    rc, err = _run(name, tmp_path / "file" / "out", monkeypatch, capsys)
    assert rc == 2 and f"{name}: error: --out" in err and "is a file, so no folder can be created" in err


@pytest.mark.parametrize("name", ["segway-leaderboard", "segway-eval", "segway-paper"])
def test_cli_refuses_a_read_only_folder_before_any_work(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _read_only(monkeypatch)
    rc, err = _run(name, tmp_path / "ro", monkeypatch, capsys)
    assert rc == 2 and f"{name}: error: --out" in err and "is not writable" in err
