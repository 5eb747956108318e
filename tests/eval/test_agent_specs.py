"""--agent forms a user tries: a file path with a factory, a module in the current folder."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from eval.registry import resolve_agent

AGENT_SOURCE = """
import numpy as np

class Hold:
    env_id = "Segway-v0"
    name = "hold"

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return np.zeros((len(observation), 1), np.float32), None

def make_agent():
    return Hold()
"""


def test_a_python_file_path_names_a_factory(tmp_path: Path) -> None:
    (tmp_path / "my_agent_file.py").write_text(AGENT_SOURCE)
    agent = resolve_agent(f"{tmp_path / 'my_agent_file.py'}:make_agent")
    assert agent.name == "hold" and agent.predict(np.zeros((2, 6)))[0].shape == (2, 1)
    with pytest.raises(ValueError, match=r"there is no file"):
        resolve_agent(f"{tmp_path / 'missing.py'}:make_agent")


def test_a_module_in_the_current_folder_imports_without_pythonpath(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "cwd_agent_module.py").write_text(AGENT_SOURCE)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    assert resolve_agent("cwd_agent_module:make_agent").name == "hold"
    with pytest.raises(
        ValueError, match=r"cannot import module 'nosuch_mod'.*or name the file: path/to/nosuch_mod\.py:f"
    ):
        resolve_agent("nosuch_mod:f")
