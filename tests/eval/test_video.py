"""segway-eval --video: a playable GIF of the scored episode, with the time, r and rider mass drawn."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pygame")
from PIL import Image

from eval.cli import eval_main
from eval.video import SIZE, render_frames, write_video


@pytest.fixture(autouse=True)
def _headless(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")


@pytest.mark.slow
def test_the_command_writes_a_gif_that_plays_in_real_time(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "lqr.gif"
    assert eval_main(["--agent", "lqr", "--scenario", "step", "--video", str(path)]) == 0
    assert f"wrote {path}" in capsys.readouterr().out
    gif = Image.open(path)
    assert gif.size == SIZE and gif.n_frames == 201  # 10 s at 20 frames per second, both ends
    assert gif.info["duration"] == 50 and gif.info["loop"] == 0
    first, last = np.asarray(gif.convert("RGB")), None
    gif.seek(gif.n_frames - 1)
    last = np.asarray(gif.convert("RGB"))
    assert not np.array_equal(first, last)  # the Segway moved to the reference


def test_the_overlay_names_the_agent_time_reference_and_mass() -> None:
    frames = render_frames("mrac", "mass-sweep", episode=0, fps=2)
    assert len(frames) == 21 and frames[0].shape == (SIZE[1], SIZE[0], 3)
    text_box = frames[0][:40, :200]
    assert (text_box < 60).all(axis=2).sum() > 200  # dark text pixels over the light background


def test_bad_requests_are_named(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"must end in \.gif or \.mp4"):
        write_video("lqr", "step", tmp_path / "x.avi")
    with pytest.raises(ValueError, match=r"episode must be in \[0, "):
        write_video("lqr", "step", tmp_path / "x.gif", episode=10_000)
    if importlib.util.find_spec("imageio_ffmpeg") is None:
        with pytest.raises(ImportError, match="pip install imageio imageio-ffmpeg"):
            write_video("lqr", "step", tmp_path / "x.mp4")
