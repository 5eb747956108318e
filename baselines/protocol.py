"""The one interface every agent of the benchmark satisfies (SB3's ``PolicyPredictor``)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Agent"]


@runtime_checkable
class Agent(Protocol):
    """An agent: SB3's ``PolicyPredictor`` protocol, signature for signature.

    ``predict(observation, state=None, episode_start=None, deterministic=False) -> (action, state)``

    - ``observation``: ``(n_envs, obs_dim)`` (the normal case) or one ``(obs_dim,)`` observation
      of the env the agent runs on, in that env's order.
    - ``state``: the agent's memory (Kalman estimate, MRAC gains, PID integrators, an RNN's
      hidden state), batched over the rows, as returned by the previous call; ``None`` means every
      row starts a fresh episode.
    - ``episode_start``: ``(n_envs,)`` booleans; the rows where it is true are reset before acting.
    - ``action``: the env's normalised action ``a = F / max_force`` in [-1, 1], ``(n_envs, 1)``
      float32, or ``(1,)`` for a single observation.

    Because the protocol is SB3's, ``stable_baselines3.common.evaluation.evaluate_policy`` and SB3
    models themselves fit it unchanged.

    Examples
    --------
    >>> from baselines import Agent, LQRAgent
    >>> isinstance(LQRAgent(), Agent)
    True
    """

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Action for ``observation`` and the memory for the next call."""
        ...
