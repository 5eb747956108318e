"""train.curve: the training-episode fall rate over the last part of a run, from its Monitor files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from train.curve import training_fall_rate


def _monitor(segment: Path, lengths: list[int]) -> None:
    segment.mkdir(parents=True)
    lines = ["#" + json.dumps({"t_start": 0.0, "env_id": "SegwayTrain-v0"}), "r,l,t"]
    lines += [f"1.0,{n},{i + 1.0}" for i, n in enumerate(lengths)]
    (segment / "0.monitor.csv").write_text("\n".join(lines) + "\n")


def test_the_fall_rate_counts_short_episodes_in_the_last_tenth(tmp_path: Path) -> None:
    # 9 falls of 100 steps, then 10 full episodes with one fall: the last tenth of 10 000 steps = 1 000 steps
    _monitor(tmp_path / "monitor" / "0000000000", [100] * 9 + [1000] * 8)
    _monitor(tmp_path / "monitor" / "0000008900", [1000, 500, 1000])  # a resumed segment, counted from its start
    rate = training_fall_rate(tmp_path)
    assert rate["from_step"] == pytest.approx(0.9 * 11_400)
    assert rate["episodes"] == 2 and rate["fall_rate"] == pytest.approx(0.5)
    everything = training_fall_rate(tmp_path, tail=1.0)
    assert everything["episodes"] == 20 and everything["fall_rate"] == pytest.approx(10 / 20)
    with pytest.raises(ValueError, match="tail"):
        training_fall_rate(tmp_path, tail=0.0)
