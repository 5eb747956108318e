"""Observation history: the last ``k`` observations and actions, for history-based agents.

One set of functions builds the stacked feature both at training time (the
:class:`HistoryObservation` wrapper) and at run time (:class:`agents.SB3Agent` keeps the same
history in its ``state``), so the two cannot drift apart. For a history of length ``k`` over
observations of size ``d`` the feature is ``[o_{t−k+1}, …, o_t, a_{t−k}, …, a_{t−1}]`` of size
``k·(d + 1)``; at the start of an episode the first observation is repeated and past actions are 0.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

__all__ = ["HistoryObservation", "history_advance", "history_features", "history_push", "history_reset"]

Array = NDArray[np.float32]


def history_reset(obs: Array, k: int) -> tuple[Array, Array]:
    """Fresh histories for a batch of first observations ``(n, d)``: ``((n, k, d), (n, k))``."""
    if not (isinstance(k, int) and k >= 1):
        raise ValueError(f"history length k must be an integer >= 1, got {k!r}")
    o = np.asarray(obs, dtype=np.float32)
    return np.repeat(o[:, None, :], k, axis=1), np.zeros((len(o), k), dtype=np.float32)


def history_push(history: tuple[Array, Array], obs: Array, action: Array) -> tuple[Array, Array]:
    """Histories after taking ``action`` ``(n, 1)`` (the previous step's) and observing ``obs`` ``(n, d)``."""
    past_obs, past_act = history
    new_obs = np.concatenate([past_obs[:, 1:], np.asarray(obs, dtype=np.float32)[:, None, :]], axis=1)
    new_act = np.concatenate([past_act[:, 1:], np.asarray(action, dtype=np.float32).reshape(-1, 1)], axis=1)
    return new_obs, new_act


def history_advance(obs: Array, k: int, state: Any, episode_start: NDArray[Any] | None) -> tuple[Array, Array]:
    """The histories after observing ``obs`` ``(n, d)``, from a run-time ``state`` ``(obs, actions, last_action)``.

    ``state=None`` starts fresh; rows where ``episode_start`` is true start fresh as well (what
    :class:`agents.SB3Agent` and :class:`agents.linear_policy.LinearPolicyAgent` keep in ``state``).
    """
    fresh = history_reset(obs, k)
    if state is None:
        return fresh
    past_obs, past_act, last_action = state
    hist = history_push((past_obs, past_act), obs, last_action)
    if episode_start is None:
        return hist
    starts = np.asarray(episode_start, dtype=bool)
    return np.where(starts[:, None, None], fresh[0], hist[0]), np.where(starts[:, None], fresh[1], hist[1])


def history_features(history: tuple[Array, Array]) -> Array:
    """The stacked feature ``(n, k·(d + 1))``."""
    past_obs, past_act = history
    return np.concatenate([past_obs.reshape(len(past_obs), -1), past_act], axis=1)


class HistoryObservation(gym.Wrapper[Array, Array, Array, Array], gym.utils.RecordConstructorArgs):
    """Replace the observation by the history feature of the last ``k`` observations and actions."""

    def __init__(self, env: gym.Env[Any, Any], k: int) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, k=k)
        gym.Wrapper.__init__(self, env)
        box = env.observation_space
        if not isinstance(box, spaces.Box) or len(box.shape) != 1:
            raise TypeError(f"HistoryObservation needs a 1-D Box observation space, got {box}")
        self.k = k
        low = np.concatenate([np.tile(box.low, k), -np.ones(k)]).astype(np.float32)
        high = np.concatenate([np.tile(box.high, k), np.ones(k)]).astype(np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._history: tuple[Array, Array] | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Array, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._history = history_reset(np.asarray(obs)[None], self.k)
        return history_features(self._history)[0], info

    def step(self, action: Array) -> tuple[Array, float, bool, bool, dict[str, Any]]:
        if self._history is None:
            raise RuntimeError("call reset() before step()")
        obs, reward, terminated, truncated, info = self.env.step(action)
        applied = np.clip(np.asarray(action, dtype=np.float32).reshape(1, 1), -1.0, 1.0)
        self._history = history_push(self._history, np.asarray(obs)[None], applied)
        return history_features(self._history)[0], float(reward), terminated, truncated, info
