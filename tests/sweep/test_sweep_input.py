"""segway-sweep refuses bad seeds and an unusable --out before any trial runs."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sweep.runner
from sweep.cli import main
from sweep.runner import SweepSpec
from sweep.trials import Family


@pytest.fixture
def no_trials(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    calls: list[Any] = []
    monkeypatch.setattr(sweep.runner, "run_sweep", lambda *a, **k: calls.append(a))
    return calls


@pytest.mark.parametrize(
    ("seeds", "message"),
    [(["-1"], "--seeds must be an integer in [0, 4294967295], got -1"), (["0", "1.5"], "got '1.5'")],
)
def test_bad_seeds_are_refused_by_argparse(
    seeds: list[str], message: str, tmp_path: Path, no_trials: list[Any], capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--algos", "ppo", "--seeds", *seeds, "--out", str(tmp_path / "s")])
    assert exit_info.value.code == 2 and message in capsys.readouterr().err
    assert not no_trials


def test_out_below_a_file_is_refused_before_any_trial(
    tmp_path: Path, no_trials: list[Any], capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("x")
    rc = main(["--algos", "ppo", "--seeds", "0", "--out", str(tmp_path / "file" / "s")])
    err = capsys.readouterr().err
    assert rc == 2 and "segway-sweep: error: --out" in err and "is a file, so no folder can be created" in err
    assert not no_trials


def test_spec_seeds_numpy_integers_are_seeds_and_booleans_are_not() -> None:
    family = (Family("ppo", "Segway-v0", {}),)
    seeds = SweepSpec(family, (np.int64(3), 4), ("step",)).seeds
    assert seeds == (3, 4) and all(type(s) is int for s in seeds)
    for bad in (True, -1, 2**32, 1.0):
        with pytest.raises(ValueError, match=r"seeds must be integers in \[0, 2\*\*32 - 1\]"):
            SweepSpec(family, (bad,), ("step",))
