"""``segway-paper`` writes every figure and a claim table whose verdicts come from the numbers."""

from __future__ import annotations

from pathlib import Path

import pytest

from paper.reproduce import FIGURES, main, reproduce


@pytest.mark.slow
def test_reproduce_writes_every_figure_and_the_check(tmp_path: Path) -> None:
    claims = reproduce(tmp_path / "figs")
    out = tmp_path / "figs"
    for name in FIGURES:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    text = (out / "paper_check.md").read_text(encoding="utf-8")
    assert text.count("\n| §") == len(claims) >= 12
    assert "shared/" not in text and "DESIGN.md" not in text and "Kankeu Kenne" in text, "cite the paper, not files"
    verdicts = {c.where: c.verdict for c in claims}
    # The findings the README and the issue report; if the physics or an agent changes, so do these.
    assert verdicts["§3.2, Eq. 15"].startswith("holds")
    assert verdicts["§3.2, Fig. 5"].startswith("wrong")
    assert verdicts["§6.1, Eq. 57"].startswith("wrong")
    assert verdicts["§4.2, Fig. 7"] == "holds"
    assert verdicts["§5.2.2, Figs. 15–16"].startswith("holds with Γ = 5·10⁵")
    assert not list(out.glob(".*")), "no temporary files may be left behind"


def test_main_refuses_a_file_as_out(tmp_path: Path) -> None:
    target = tmp_path / "not_a_dir"
    target.write_text("x")
    with pytest.raises(ValueError, match="out must be a directory"):
        main(["--out", str(target)])
