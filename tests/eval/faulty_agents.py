"""Agents that break the protocol in one way each (test fixtures for the checker and the board's exit code)."""

from __future__ import annotations

from typing import Any

import numpy as np
from eval_test_agents import GainAgent


class RaisingAgent(GainAgent):
    def __init__(self) -> None:
        super().__init__(name="raises")

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> Any:
        raise RuntimeError("the controller is not initialised")


class NaNAgent(GainAgent):
    def __init__(self) -> None:
        super().__init__(name="nan")

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> Any:
        return np.full((len(observation), 1), np.nan, np.float32), None


class FlatAgent(GainAgent):
    """Actions of shape (n,) instead of (n, 1)."""

    def __init__(self) -> None:
        super().__init__(name="flat")

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> Any:
        action, _ = super().predict(observation)
        return action[:, 0], None


class NoisyAgent(GainAgent):
    """Random actions even when asked for deterministic ones."""

    def __init__(self) -> None:
        super().__init__(name="noisy")
        self.rng = np.random.default_rng()

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> Any:
        action, _ = super().predict(observation)
        return np.clip(action + self.rng.normal(0.0, 0.1, action.shape), -1, 1).astype(np.float32), None


class ForgetfulAgent(GainAgent):
    """Carries an integrator in ``state`` but ignores ``episode_start`` (a new episode inherits the old one's)."""

    def __init__(self) -> None:
        super().__init__(name="forgetful")

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> Any:
        action, _ = super().predict(observation)
        total = np.zeros(len(observation)) if state is None else np.asarray(state) + np.asarray(observation)[:, 0]
        return np.clip(action + 0.01 * total[:, None], -1, 1).astype(np.float32), total


def make_good() -> GainAgent:
    return GainAgent(name="good")
