"""The Kalman filter with the MPC's law (``regulator="mpc"``): the LQR where nothing binds, riders kept past it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from baselines import Episode, ObserverLQRAgent, rollout
from eval.plant_limits import tilt_limit
from segway_env import StepReference

#: The white-noise filter of the board's kalman-lqr-white / -ff rows.
WHITE = {"process_noise_std": 25.0, "push_noise_std": 50.0, "slope_noise_std": 0.0}


def _episode(agent: ObserverLQRAgent, rider_mass: float, start: list[float], r: float, steps: int = 1000) -> Episode:
    """One episode on ``SegwayMeasured-v0`` (its default sensor noise) from ``start``, a training seed."""
    env = gym.make("SegwayMeasured-v0", rider_mass_range=None)
    options = {"reference": StepReference(r), "initial_state": start, "rider_mass": rider_mass}
    return rollout(agent, env, seed=1_000_000, options=options, steps=steps)


@pytest.mark.parametrize("feed_forward", [False, True])
def test_the_mpc_law_is_the_lqr_on_a_reachable_step(feed_forward: bool) -> None:
    """A 1 m step at 100 kg: no constraint binds, so the two laws give the same forces on the same noise."""
    mpc = ObserverLQRAgent(**WHITE, feed_forward=feed_forward, regulator="mpc")
    lqr = ObserverLQRAgent(**WHITE, feed_forward=feed_forward)
    a, b = (_episode(agent, 100.0, [0.0, 0.0, 0.0, 0.0], 1.0, steps=600) for agent in (mpc, lqr))
    np.testing.assert_allclose(a.actions, b.actions, rtol=0, atol=1e-6)  # float32 actions
    assert mpc.mpc is not None and mpc.mpc.qp_rows == 0 and lqr.mpc is None


@pytest.mark.parametrize("tilt", [0.92, -0.92])
def test_the_mpc_law_keeps_a_heavy_rider_from_a_tilt_the_lqr_law_drops(tilt: float) -> None:
    """140 kg from ±0.92 θ_lim at rest (the board's tilt-edge starts at 0.90)."""
    start = [0.0, 0.0, tilt * tilt_limit(140.0), 0.0]
    assert _episode(ObserverLQRAgent(**WHITE), 140.0, start, 0.0, steps=300).fell
    agent = ObserverLQRAgent(**WHITE, regulator="mpc")
    ep = _episode(agent, 140.0, start, 0.0)
    assert not ep.fell and agent.mpc is not None
    assert agent.mpc.qp_rows > 0 and agent.mpc.fallbacks == 0


def test_the_mpc_law_governs_a_long_step_for_a_heavy_rider() -> None:
    """2.6 m from rest at 160 kg (not a board condition): the LQR law falls, the governed target arrives."""
    assert _episode(ObserverLQRAgent(**WHITE, feed_forward=True), 160.0, [0.0] * 4, 2.6, steps=400).fell
    ep = _episode(ObserverLQRAgent(**WHITE, feed_forward=True, regulator="mpc"), 160.0, [0.0] * 4, 2.6)
    assert not ep.fell and abs(ep.states[-1, 0] - 2.6) < 0.1


def test_the_mpc_memory_rides_beside_the_estimate_and_resets() -> None:
    agent = ObserverLQRAgent(**WHITE, regulator="mpc")
    assert agent.mpc is not None
    obs = np.array([[0.0, 0.3, 0.0, 0.0], [0.2, 0.0, 3.0, 0.0]])  # a large tilt; a far target
    _, state = agent.predict(obs)
    assert state is not None and len(state) == 4  # (ẑ, the QP's primal and dual, the governed target)
    assert state[0].shape == (2, 4) and 0.2 < state[3][1] < 3.0  # the far target is governed
    assert np.any(state[1][0] != 0.0)  # the tilted row's QP plan, kept to warm start the next solve
    _, state = agent.predict(obs[[1, 1]], state, episode_start=np.array([True, False]))
    assert state is not None and np.all(state[1][0] == 0.0)  # the restarted row has no plan left


def test_the_regulator_must_be_named() -> None:
    with pytest.raises(ValueError, match="regulator must be one of"):
        ObserverLQRAgent(regulator="pid")
