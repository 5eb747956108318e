"""The repository stands on its own: no tracked file outside ``tests/`` points at files a user does not have,
and the numbers docs/model.md quotes are the ones the code computes."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import control
import numpy as np
import pytest

from segway_env.dynamics import OUTPUT_MATRIX, linearize

ROOT = Path(__file__).resolve().parent.parent
#: Paths of the project's private workspace: the design notes and the paper's text are not shipped.
FORBIDDEN = re.compile(r"shared/|DESIGN\.md")


def _tracked_files() -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: the tracked files are unknown")
    listing = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout.split("\0")
    return [name for name in listing if name and not name.startswith("tests/")]


def test_no_tracked_file_outside_tests_cites_the_private_workspace() -> None:
    offenders = []
    for name in _tracked_files():
        path = ROOT / name
        if not path.is_file():  # deleted in the work tree but still in the index
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:  # binary: model zips, PNGs
            continue
        offenders += [
            f"{name}:{i}: {line.strip()}" for i, line in enumerate(text.splitlines(), 1) if FORBIDDEN.search(line)
        ]
    assert not offenders, "cite docs/model.md (or another docs/ page) instead:\n" + "\n".join(offenders)


def test_the_check_finds_a_citation() -> None:
    """The pattern is not vacuous: the citations this repository used to carry are caught."""
    assert FORBIDDEN.search("The model follows the review paper in `shared/seed/`")
    assert FORBIDDEN.search("(DESIGN.md §3)")
    assert not FORBIDDEN.search("see docs/model.md §6")


def _model_doc() -> str:
    return (ROOT / "docs" / "model.md").read_text(encoding="utf-8")


def test_model_doc_quotes_the_linearisation_the_code_computes() -> None:
    doc = _model_doc().replace("−", "-")  # the page prints typographic minus signs
    A, B = linearize()
    assert f"B = [0, {B[1, 0]:.6f}, 0, {B[3, 0]:.6f}]ᵀ" in doc
    eig = sorted(np.linalg.eigvals(A).real)
    quoted = "{0, -0.00227, -7.6197, +7.5990}"
    assert quoted in doc
    np.testing.assert_allclose(eig, [-7.6197, -0.00227, 0.0, 7.5990], atol=5e-5)
    assert np.linalg.matrix_rank(control.ctrb(A, B)) == 4 == np.linalg.matrix_rank(control.obsv(A, OUTPUT_MATRIX))


def test_model_doc_lists_six_errata_and_cites_the_paper_by_reference() -> None:
    doc = _model_doc()
    errata = doc[doc.index("## 6.") :]
    assert [int(n) for n in re.findall(r"^(\d)\. \*\*", errata, flags=re.MULTILINE)] == [1, 2, 3, 4, 5, 6]
    assert "Kankeu Kenne" in doc and "the case of Segway" in doc
