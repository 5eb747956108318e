"""The observation history: the training wrapper and the run-time agent build the same features."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import segway_env  # noqa: F401
from segway_env.history import HistoryObservation, history_features, history_push, history_reset


def test_reset_and_push_layout() -> None:
    hist = history_reset(np.array([[1.0, 2.0]], dtype=np.float32), k=3)
    np.testing.assert_array_equal(history_features(hist), [[1, 2, 1, 2, 1, 2, 0, 0, 0]])
    hist = history_push(hist, np.array([[3.0, 4.0]], dtype=np.float32), np.array([[0.5]], dtype=np.float32))
    np.testing.assert_array_equal(history_features(hist), [[1, 2, 1, 2, 3, 4, 0, 0, 0.5]])
    with pytest.raises(ValueError, match="history length k must be an integer >= 1, got 0"):
        history_reset(np.zeros((1, 2), dtype=np.float32), 0)


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version")
def test_wrapper_space_and_check_env() -> None:
    from gymnasium.utils.env_checker import check_env

    env = HistoryObservation(gym.make("SegwayMeasured-v0"), k=4)
    assert env.observation_space.shape == (4 * 5,)
    check_env(env, skip_render_check=True)


class _RecordingModel:
    """A stand-in for an SB3 model (test fixture): returns a fixed linear map of its input, records inputs."""

    def __init__(self, dim: int) -> None:
        self.weights = np.linspace(-0.05, 0.05, dim).astype(np.float32)
        self.seen: list[np.ndarray] = []

    def predict(self, features: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        self.seen.append(features.copy())
        return np.tanh(features @ self.weights)[:, None], None


def test_agent_history_equals_wrapper_history() -> None:
    from agents import SB3Agent

    k = 5
    model = _RecordingModel(k * 5)
    agent = SB3Agent(model, "SegwayMeasured-v0", None, history=k)
    wrapped = HistoryObservation(gym.make("SegwayMeasured-v0"), k=k)
    plain = gym.make("SegwayMeasured-v0")
    w_obs, _ = wrapped.reset(seed=3)
    p_obs, _ = plain.reset(seed=3)
    state = None
    for step in range(40):
        action, state = agent.predict(p_obs[None], state=state, episode_start=np.array([step == 0]))
        np.testing.assert_array_equal(model.seen[-1][0], w_obs)
        w_obs, *_ = wrapped.step(action[0])
        p_obs, *_ = plain.step(action[0])
    # a new episode resets the row
    p_obs, _ = plain.reset(seed=4)
    w_obs, _ = wrapped.reset(seed=4)
    agent.predict(p_obs[None], state=state, episode_start=np.array([True]))
    np.testing.assert_array_equal(model.seen[-1][0], w_obs)
