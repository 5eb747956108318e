"""docs/submit_agent.md's template passes the checker it tells the reader to run."""

from __future__ import annotations

import re
from pathlib import Path

from eval.check import check_agent

DOC = Path(__file__).resolve().parents[2] / "docs" / "submit_agent.md"


def test_the_template_passes_the_check(tmp_path: Path) -> None:
    blocks = re.findall(r"```python\n(# my_agent\.py\n.*?)```", DOC.read_text(), flags=re.S)
    assert len(blocks) == 1, "the template block is gone from docs/submit_agent.md"
    (tmp_path / "my_agent.py").write_text(blocks[0])
    report = check_agent(f"{tmp_path / 'my_agent.py'}:make_agent")
    assert report.ok and all(c.status == "ok" for c in report.checks), report.text()
