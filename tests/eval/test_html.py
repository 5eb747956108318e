"""index.html: a self-contained, sortable board, loaded in a real headless Chromium when one is installed."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from eval.html import write_animations
from eval.leaderboard import run_leaderboard, write_board

AGENTS = ["lqr", "balance-only", "faulty_agents:RaisingAgent"]
BROWSER = next((b for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("pygame")
    out = tmp_path_factory.mktemp("board")
    board = run_leaderboard(AGENTS, ["step", "push"], episodes=1, frequency=False, progress=False)
    animations = write_animations([*AGENTS, "mrac"], [a.name for a in board.agents])
    write_board(board, out, workers=0, animations=animations)
    return out / "index.html"


def test_the_page_is_self_contained_and_holds_every_row(page: Path) -> None:
    text = page.read_text()
    assert not re.findall(r'(?:src|href)="(?!data:)', text), "the page must not load any other file"
    names = re.findall(r'<td class="name">([^<]*)</td>', text)
    assert sorted(names) == sorted(["lqr", "balance-only", "raises", "mrac"])
    kinds = dict(zip(names, re.findall(r'<td class="kind">([^<]*)</td>', text), strict=True))
    assert kinds == {"lqr": "classical", "balance-only": "sanity", "mrac": "classical", "raises": "unspecified"}
    assert text.count('src="data:image/gif;base64,') == 3  # the failing agent has no animation
    assert text.count('src="data:image/png;base64,') >= 1  # the figures
    assert "the controller is not initialised" in text  # the n/a's reason, on hover


def _chromium(*args: str) -> subprocess.CompletedProcess[str]:
    assert BROWSER is not None
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0"]
    return subprocess.run([BROWSER, *flags, *args], capture_output=True, text=True, timeout=120)


@pytest.mark.skipif(BROWSER is None, reason="no headless Chromium to load index.html in (apt-get install -y chromium)")
def test_in_a_headless_browser_it_loads_without_errors_and_sorts(page: Path) -> None:
    loaded = _chromium("--dump-dom", f"{page.as_uri()}#sort=score")
    assert loaded.returncode == 0, loaded.stderr
    assert "CONSOLE" not in loaded.stderr, loaded.stderr  # no JavaScript error or warning
    order = re.findall(r'<td class="name">([^<]*)</td>', loaded.stdout)
    assert order == ["balance-only", "lqr", "mrac", "raises"]  # ascending score, n/a last
    assert 'data-order="asc"' in loaded.stdout


@pytest.mark.skipif(
    BROWSER is None, reason="no headless Chromium to take a screenshot with (apt-get install -y chromium)"
)
def test_a_screenshot_shows_a_rendered_page(page: Path, tmp_path: Path) -> None:
    from PIL import Image

    shot = tmp_path / "board.png"
    taken = _chromium("--hide-scrollbars", "--window-size=1100,1400", f"--screenshot={shot}", page.as_uri())
    assert taken.returncode == 0 and shot.is_file(), taken.stderr
    pixels = np.asarray(Image.open(shot).convert("L"))
    assert pixels.shape == (1400, 1100)
    assert (pixels < 100).mean() > 0.005 and (pixels > 200).mean() > 0.5  # dark text and figures on white
