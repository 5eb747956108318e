"""Ctrl-C on segway-sweep, then the same command again: the trials resume from their checkpoints."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from sweep_helpers import TINY

from sweep.trials import read_trial
from train.checkpoints import latest_checkpoint

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_ctrl_c_then_the_same_command_resumes_the_trials(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    args = [a if a != "256" else "3000" for a in TINY]  # --timesteps: long enough to interrupt
    cmd = [sys.executable, "-m", "sweep.cli", *args, "--backend", "inline", "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 240
    monitors = out / "trials"
    while not any(len(p.read_text().splitlines()) > 4 for p in monitors.rglob("monitor/*/*.csv")):
        assert proc.poll() is None and time.monotonic() < deadline, "the first trial did not start training"
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does: the whole process group
    _, err = proc.communicate(timeout=240)
    assert proc.returncode == 130, err
    assert "run the same command again to resume" in err and "--resume" not in err
    first = sorted(p for p in monitors.iterdir() if p.is_dir())[0]
    record = read_trial(first)
    assert record is not None and record["status"] == "interrupted"
    found = latest_checkpoint(first)
    assert found is not None and found[1] == record["attempts"][-1]["checkpoint_steps"]
    kept = found[0]

    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    record = read_trial(first)
    assert record is not None and record["status"] == "done", again.stderr
    assert record["attempts"][-1]["resumed_from_steps"] == found[1]
    assert kept.is_file(), "the checkpoint of the interrupted attempt was deleted"
    assert again.returncode == 0, again.stderr
    assert json.loads((first / "run.json").read_text())["timesteps"] >= 3000
