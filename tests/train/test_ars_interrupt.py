"""train.ars: a signal in mid-iteration (inside the compiled kernel) stops after that iteration's checkpoint."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest

from train.ars import search
from train.ars.cli import main
from train.ars.state import CHECKPOINT_FILE


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_during_an_iteration_exits_130_with_its_checkpoint(
    sig: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    original = search.episode_costs
    calls: list[int] = []

    def costs_then_signal(*args: object, **kwargs: object) -> object:
        calls.append(1)
        if len(calls) == 2:  # while an early iteration's episodes run
            os.kill(os.getpid(), sig)
        return original(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(search, "episode_costs", costs_then_signal)
    args = ["--seeds", "0", "--iterations", "3", "--directions", "1", "--top", "1", "--episodes", "1"]
    args += ["--validation-episodes", "2", "--out", str(tmp_path)]
    assert main(args) == 130
    saved = json.loads((tmp_path / "seed0" / CHECKPOINT_FILE).read_text())
    err = capsys.readouterr().err
    assert 1 <= saved["iteration"] < 3  # the iteration in progress finished and was saved, no further one ran
    assert f"it {saved['iteration'] + 1}:" not in err and "continue with --resume" in err
    monkeypatch.setattr(search, "episode_costs", original)
    assert main([*args, "--resume"]) == 0 and (tmp_path / "seed0" / "run.json").is_file()
