"""Shared fixtures of the classical-agent tests: one instance of every agent, and step episodes."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import pytest

import segway_env  # noqa: F401 - registers the env ids
from baselines import Episode, LQRAgent, LQRFeedForwardAgent, MPCAgent, MRACAgent, ObserverLQRAgent, PIDAgent, rollout

AGENT_CLASSES = (LQRAgent, LQRFeedForwardAgent, MPCAgent, ObserverLQRAgent, MRACAgent, PIDAgent)


@pytest.fixture(params=AGENT_CLASSES, ids=lambda c: c.__name__)
def agent(request: pytest.FixtureRequest) -> Any:
    """A default-constructed agent of every class."""
    return request.param()


def step_episode(agent: Any, rider_mass: float | None = None, seed: int = 0, steps: int = 1000) -> Episode:
    """A 1 m step from rest on the agent's own env (``rider_mass_range=None``: nominal unless given)."""
    env = gym.make(agent.env_id, rider_mass_range=None)
    options: dict[str, Any] = {"reference": "step", "initial_state": [0.0, 0.0, 0.0, 0.0]}
    if rider_mass is not None:
        options["rider_mass"] = rider_mass
    return rollout(agent, env, seed=seed, options=options, steps=steps)
