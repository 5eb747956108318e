"""Absurd rider masses are refused with the range the env resolves (no unresolved physics)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import segway_env  # noqa: F401 - registers the ids
from segway_env.config import MAX_POLE_DT, MIN_RIDER_MASS, EnvConfig
from segway_env.dynamics import linearize


def test_the_heaviest_rider_is_where_the_pole_meets_the_sampling_limit() -> None:
    cfg = EnvConfig()
    low, high = cfg.rider_mass_limits
    assert low == MIN_RIDER_MASS and 1000.0 < high < 1e5

    def pole_dt(m: float) -> float:
        return float(np.max(np.linalg.eigvals(linearize(cfg.params.with_rider_mass(m))[0]).real)) * cfg.dt

    assert pole_dt(high) <= MAX_POLE_DT < pole_dt(high * 1.001)
    assert EnvConfig(dt=0.005).rider_mass_limits[1] > high  # a faster sampling resolves heavier riders


@pytest.mark.parametrize("mass", [1e6, 1e-6, 0.5])
def test_reset_refuses_an_absurd_rider_mass_with_the_range(mass: float) -> None:
    env = gym.make("Segway-v0")
    with pytest.raises(
        ValueError,
        match=r"options\['rider_mass'\]=.* kg is outside the rider masses this env resolves, \[1, 30\d\d\] kg",
    ):
        env.reset(seed=0, options={"rider_mass": mass})
    env.reset(seed=0, options={"rider_mass": 80.0})  # a plausible one still runs


@pytest.mark.parametrize("bounds", [(1.0, 1e9), (1e-6, 100.0)])
def test_a_mass_range_outside_the_limits_is_refused(bounds: tuple[float, float]) -> None:
    with pytest.raises(ValueError, match=r"rider_mass_range (low|high)=.* is outside the rider masses"):
        gym.make("Segway-v0", rider_mass_range=bounds)


def test_the_vector_env_refuses_them_too() -> None:
    envs = gym.make_vec("Segway-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="outside the rider masses"):
        envs.reset(seed=0, options={"rider_mass": 1e6})
