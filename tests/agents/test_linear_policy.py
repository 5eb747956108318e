"""LinearPolicyAgent: the action is the clipped linear map of the -v1 features; bad files and shapes are named."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents.linear_policy import POLICY_FILE, LinearPolicyAgent
from segway_env.formulation import v1_features


def test_action_is_the_clipped_linear_map_of_the_v1_features() -> None:
    w = np.array([0.5, 0.1, 3.0, 0.2, 0.0, -0.01])
    scale = np.array([0.5, 1.0, 0.1, 1.0, 1.0, 2.0])
    agent = LinearPolicyAgent(w, scale)
    obs = np.array([[1.2, 0.1, 0.02, -0.1, 1.0, 0.0], [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]], dtype=np.float32)
    action, state = agent.predict(obs)
    expected = np.clip((v1_features(obs, "state").astype(np.float64) / scale) @ w, -1, 1)
    assert state is None and action.shape == (2, 1)
    assert np.allclose(action[:, 0], expected) and action[1, 0] == 1.0
    single, _ = agent.predict(obs[0])
    assert single.shape == (1,)
    assert agent.env_id == "Segway-v0"


def test_round_trip_and_bad_inputs(tmp_path: Path) -> None:
    agent = LinearPolicyAgent(np.ones(4), np.ones(4), "measured", name="m")
    (tmp_path / POLICY_FILE).write_text(json.dumps(agent.to_dict()))
    loaded = LinearPolicyAgent.load(tmp_path)
    assert loaded.env_id == "SegwayMeasured-v0" and np.array_equal(loaded.weights, agent.weights)
    with pytest.raises(ValueError, match="6 entries"):
        LinearPolicyAgent(np.ones(4), np.ones(4), "state")
    with pytest.raises(ValueError, match="scale"):
        LinearPolicyAgent(np.ones(6), np.zeros(6))
    with pytest.raises(ValueError, match="missing"):
        LinearPolicyAgent.load(tmp_path / "nope")
    (tmp_path / POLICY_FILE).write_text("{}")
    with pytest.raises(ValueError, match="not a linear policy"):
        LinearPolicyAgent.load(tmp_path)


def test_history_policy_keeps_features_and_actions_in_state() -> None:
    from segway_env.history import history_features, history_push, history_reset

    agent = LinearPolicyAgent(np.linspace(-1, 1, 10), np.ones(10), "measured", history=2)
    o1 = np.array([[0.1, 0.01, 0.0, 0.0]], dtype=np.float32)
    o2 = np.array([[0.2, 0.02, 0.5, 0.1]], dtype=np.float32)
    a1, state = agent.predict(o1, episode_start=np.ones(1, dtype=bool))
    a2, state = agent.predict(o2, state=state, episode_start=np.zeros(1, dtype=bool))
    hist = history_push(history_reset(v1_features(o1, "measured"), 2), v1_features(o2, "measured"), a1)
    assert np.allclose(a2[:, 0], np.clip(history_features(hist).astype(np.float64) @ agent.weights, -1, 1))
    with pytest.raises(ValueError, match="history"):
        LinearPolicyAgent(np.ones(10), np.ones(10), "measured", history=-1)
