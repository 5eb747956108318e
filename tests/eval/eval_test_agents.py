"""Known-answer test agents for the evaluator (test fixtures, not shipped agents)."""

from __future__ import annotations

from typing import Any

import control
import numpy as np

from segway_env import CostWeights
from segway_env.dynamics import linearize

MAX_FORCE = 500.0


class ConstantAgent:
    """Always the same normalised action; stateless."""

    def __init__(self, value: float, env_id: str = "Segway-v0", name: str = "constant") -> None:
        self.value = value
        self.env_id = env_id
        self.name = name
        self.calls: list[np.ndarray[Any, Any]] = []

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> tuple[np.ndarray[Any, Any], Any]:
        obs = np.asarray(observation)
        self.calls.append(obs.copy())
        return np.full((obs.shape[0], 1), self.value, dtype=np.float32), None


class GainAgent:
    """Static state feedback ``a = k·(s − [r, ṙ, 0, 0])`` with the env's own LQR weights (continuous design)."""

    def __init__(self, name: str = "gain-lqr", scale: float = 1.0, with_statespace: bool = True) -> None:
        a, b = linearize()
        w = CostWeights()
        k, _, _ = control.lqr(a, b, w.state_matrix, w.input_matrix(MAX_FORCE))
        self.k = -np.asarray(k).reshape(4) / MAX_FORCE * scale
        self.env_id = "Segway-v0"
        self.name = name
        if not with_statespace:
            self.as_statespace = None  # type: ignore[assignment]

    @property
    def gain(self) -> np.ndarray[Any, Any]:
        """Gain on the observation ``[x, ẋ, θ, θ̇, r, ṙ]``."""
        return np.concatenate([self.k, [-self.k[0], -self.k[1]]])

    def as_statespace(self) -> control.StateSpace:  # type: ignore[no-redef]
        return control.ss(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((1, 0)), self.gain.reshape(1, 6))

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> tuple[np.ndarray[Any, Any], Any]:
        obs = np.asarray(observation, dtype=np.float64)
        a = obs @ self.gain
        return np.clip(a, -1, 1).reshape(-1, 1).astype(np.float32), None


class CountingAgent(GainAgent):
    """Stateful: counts periods per row since its episode_start (checks the runner's state handling)."""

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> tuple[np.ndarray[Any, Any], Any]:
        n = np.asarray(observation).shape[0]
        count = np.zeros(n, dtype=np.int64) if state is None else np.asarray(state).copy()
        if episode_start is not None:
            count[np.asarray(episode_start, bool)] = 0
        action, _ = super().predict(observation)
        return action, count + 1
