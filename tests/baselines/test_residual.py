"""The residual base law: lqr-ff on -v1 observations is LQRFeedForwardAgent on the -v0 ones, noise included."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import segway_env  # noqa: F401 - registers the ids
from baselines import LQRFeedForwardAgent
from baselines.residual import ResidualLaw, residual_law
from segway_env.formulation import v1_features
from segway_env.randomisation import family_variants


def _v0_observations(kwargs: dict[str, Any], seed: int, steps: int = 300) -> np.ndarray:
    """The ``Segway-v0`` observations of an ``lqr-ff`` episode with the family settings ``kwargs``."""
    env = gym.make("Segway-v0", **kwargs)
    agent = LQRFeedForwardAgent()
    obs, _ = env.reset(seed=seed, options={"reference": "sine"})
    seen = [obs]
    for _ in range(steps):
        action, _ = agent.predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
        seen.append(obs)
        if terminated or truncated:
            break
    return np.stack(seen)


@pytest.mark.parametrize("family", ["nominal", "noise", "push", "delay"])
def test_zero_policy_is_lqr_ff_on_the_v0_observations(family: str) -> None:
    kwargs = next(k for f, k in family_variants("state") if f == family)
    obs = _v0_observations(kwargs, seed=1_000_000)
    expected, _ = LQRFeedForwardAgent().predict(obs)
    got = ResidualLaw("lqr-ff", 0.5).combine(v1_features(obs, "state"), np.zeros(len(obs)))
    assert got.shape == expected.shape == (len(obs), 1)
    np.testing.assert_allclose(got, expected, atol=1e-5)  # float32 v1 features against float64 ones


def test_the_policy_moves_the_base_by_scale_times_its_action_then_the_sum_is_clipped() -> None:
    law = ResidualLaw("lqr-ff", 0.25)
    obs = np.array([[0.1, 0.0, 0.02, 0.0, 0.0, 0.3], [3.0, 0.0, 0.0, 0.0, 0.0, 0.0]], dtype=np.float32)
    base = law.base_action(obs)
    assert abs(base[0]) < 0.7 and base[1] > 1.0  # one inside the force range, one saturating
    out = law.combine(obs, np.array([1.0, -1.0]))
    np.testing.assert_allclose(out[:, 0], [base[0] + 0.25, min(base[1] - 0.25, 1.0)], rtol=1e-6)
    assert law.combine(obs[0], np.array([0.0])).shape == (1,)  # one observation: the env's action shape


@pytest.mark.parametrize(
    ("law", "scale", "match"),
    [("lqr", 0.5, "residual must be one of"), ("lqr-ff", 0.0, "residual_scale"), ("lqr-ff", 1.5, "residual_scale")],
)
def test_bad_settings_are_named(law: str, scale: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ResidualLaw(law, scale)


def test_the_run_record_round_trips_and_bad_ones_are_named() -> None:
    law = ResidualLaw("lqr-ff", 0.5)
    assert residual_law(law.to_dict()) == law and residual_law(None) is None
    with pytest.raises(ValueError, match="a residual record must be"):
        residual_law("lqr-ff")
    with pytest.raises(ValueError, match="6 entries"):
        law.base_action(np.zeros(4))
