"""Shared helpers of the segway_env tests."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

Rollout = Callable[..., tuple[np.ndarray, np.ndarray]]


def _seeded_rollout(env: gym.Env[Any, Any], seed: int, steps: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Observations and rewards of ``steps`` small random actions (drawn from ``seed``), resetting on episode ends."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    observations, rewards = [obs], []
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-0.05, 0.05, size=1).astype(np.float32))
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            obs, _ = env.reset()
    return np.array(observations), np.array(rewards)


def _falls_with_observations_in_space(env: gym.Env[Any, Any], steps: int) -> int:
    """Random actions for ``steps`` steps; assert every observation lies in the space; return the falls."""
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    falls = 0
    for _ in range(steps):
        assert env.observation_space.contains(obs)
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            assert env.observation_space.contains(obs)
            falls += int(terminated)
            obs, _ = env.reset()
    return falls


@pytest.fixture
def falls_with_observations_in_space() -> Callable[[gym.Env[Any, Any], int], int]:
    """:func:`_falls_with_observations_in_space`, for the observation-space tests of every backend."""
    return _falls_with_observations_in_space


@pytest.fixture
def seeded_rollout() -> Rollout:
    """:func:`_seeded_rollout`, for the determinism tests of every backend."""
    return _seeded_rollout
