"""SB3Agent loading errors and the shipped zoo."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import segway_env  # noqa: F401
from agents import AgentLoadError, SB3Agent
from agents.zoo import load_zoo_agent, zoo_names


def test_missing_directory_and_files(tmp_path: Path) -> None:
    with pytest.raises(AgentLoadError, match="is not a directory"):
        SB3Agent.load(tmp_path / "nope")
    with pytest.raises(AgentLoadError, match=r"run\.json is missing"):
        SB3Agent.load(tmp_path)
    (tmp_path / "run.json").write_text(json.dumps({"algo": "ppo", "env_id": "Segway-v0"}))
    with pytest.raises(AgentLoadError, match=r"model\.zip is missing"):
        SB3Agent.load(tmp_path)


def test_corrupt_model_file_gives_a_clear_error(tmp_path: Path) -> None:
    (tmp_path / "run.json").write_text(json.dumps({"algo": "ppo", "env_id": "Segway-v0"}))
    (tmp_path / "model.zip").write_bytes(b"this is not a zip file")
    with pytest.raises(AgentLoadError, match=r"model\.zip is not a loadable ppo model \(ValueError: .*zip-file"):
        SB3Agent.load(tmp_path)


def test_bad_run_json(tmp_path: Path) -> None:
    (tmp_path / "run.json").write_text("{not json")
    with pytest.raises(AgentLoadError, match="not valid JSON"):
        SB3Agent.load(tmp_path)
    (tmp_path / "run.json").write_text(json.dumps({"algo": "dqn", "env_id": "Segway-v0"}))
    with pytest.raises(AgentLoadError, match="algo must be one of"):
        SB3Agent.load(tmp_path)


def test_unknown_zoo_name() -> None:
    with pytest.raises(AgentLoadError, match="no zoo agent 'nope'"):
        load_zoo_agent("nope")


@pytest.mark.parametrize("name", zoo_names())
def test_zoo_agent_keeps_the_nominal_rider_upright(name: str) -> None:
    agent = load_zoo_agent(name)
    env = gym.make(agent.env_id, rider_mass_range=None)
    obs, _ = env.reset(seed=0, options={"reference": "step"})
    state, start = None, np.ones(1, dtype=bool)
    for _ in range(1000):
        action, state = agent.predict(obs[None], state=state, episode_start=start)
        start = np.zeros(1, dtype=bool)
        obs, _, terminated, truncated, info = env.step(action[0])
        assert not terminated, f"{name} let the nominal rider fall at t = {info['time']:.2f} s"
        if truncated:
            break
    assert truncated
