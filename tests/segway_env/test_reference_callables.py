"""A user's reference callable that returns the wrong thing is a named error at reset, not deep inside."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import segway_env  # noqa: F401 - registers the ids


def test_a_float_returning_reference_names_the_expected_pair() -> None:
    env = gym.make("Segway-v0", reference=lambda t: 0.5)
    with pytest.raises(
        TypeError, match=r"must return the pair \(r, r_dot\) in m and m/s, got 0\.5 \(float\) at t=0\.0 s"
    ):
        env.reset(seed=0)


def test_a_non_finite_reference_is_refused_with_its_time() -> None:
    env = gym.make("Segway-v0", reference=lambda t: (math.inf if t > 0.05 else 0.0, 0.0))
    with pytest.raises(ValueError, match=r"returned a non-finite value at t=0\.06 s"):
        env.reset(seed=0)


def test_a_scalar_only_reference_still_works() -> None:
    env = gym.make("Segway-v0", reference=lambda t: (1.0 if float(t) > 1.0 else 0.0, 0.0))
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(obs))
