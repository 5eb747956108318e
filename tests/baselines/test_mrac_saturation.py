"""MRAC under an actuator it is not told is saturated: the shortfall is read from the state, hedged, not adapted on."""

from __future__ import annotations

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

from baselines import LQRAgent, MRACAgent
from eval.runner import run_scenario
from eval.scenarios import get_scenario
from segway_env import StepReference

# A seed of the saturation scenario's episodes outside the board's, where the MRAC without the
# shortfall estimate drops the rider and the LQR keeps it (found on the tuning seeds 1 080 000 +).
DROPPED_SEED = 1_080_035


def _saturated_step(agent: MRACAgent, steps: int) -> tuple[list[np.ndarray], list[float], np.ndarray]:
    """1 m step at 175 N: the estimated shortfall of every period, the true one, and the last gains."""
    env = gym.make("Segway-v0", rider_mass_range=None, force_limit=175.0)
    obs, _ = env.reset(seed=0, options={"reference": StepReference(1.0)})
    state = None
    estimated, true = [], []
    for _ in range(steps):
        if state is not None:
            estimated.append(agent._shortfall(obs[None, :4].astype(np.float64), state[4], state[5]))
        action, state = agent.predict(obs, state)
        asked = float(action[0]) * agent.max_force
        true.append(float(np.clip(asked, -175.0, 175.0) - asked))
        obs, _, terminated, _, _ = env.step(action)
        assert not terminated
    assert state is not None
    return estimated, true[:-1], state[1]


def test_the_shortfall_is_read_from_the_state_response() -> None:
    agent = MRACAgent()
    estimated, true, _ = _saturated_step(agent, 80)
    est, short = np.concatenate(estimated), np.asarray(true)
    saturated = np.abs(short) > 1.2 * agent.saturation_threshold
    assert saturated.sum() >= 20  # the start of the step, then the braking
    np.testing.assert_allclose(est[saturated], short[saturated], rtol=0.1)
    assert np.all(est[np.abs(short) < 0.8 * agent.saturation_threshold] == 0.0)  # below the gate: none


def test_no_shortfall_and_no_freeze_on_an_unsaturated_step() -> None:
    agent = MRACAgent()
    env = gym.make("Segway-v0", rider_mass_range=None)
    obs, _ = env.reset(seed=0, options={"reference": StepReference(0.5)})
    state = None
    for _ in range(300):
        if state is not None:
            assert agent._shortfall(obs[None, :4].astype(np.float64), state[4], state[5])[0] == 0.0
        action, state = agent.predict(obs, state)
        obs, *_ = env.step(action)


def test_gains_do_not_adapt_while_saturated() -> None:
    """The first periods of the step saturate: the gains move only by the σ-leakage (zero at the design gains)."""
    agent = MRACAgent()
    _, true, kx = _saturated_step(agent, 6)
    assert all(abs(t) > agent.saturation_threshold for t in true)
    np.testing.assert_allclose(kx[0], agent.kx0, rtol=1e-12)
    off = MRACAgent(saturation_threshold=None)
    _, _, kx_off = _saturated_step(off, 6)
    assert np.abs(kx_off[0] / off.kx0 - 1.0).max() > 1e-4  # without the estimate it adapts on the saturation


def test_keeps_the_rider_its_frozen_twin_keeps_under_saturation() -> None:
    spec = get_scenario("saturation")
    episode = replace(spec.episodes[0], seed=DROPPED_SEED)
    runs = {
        name: run_scenario(agent, spec, episodes=[episode])
        for name, agent in (
            ("lqr", LQRAgent()),
            ("mrac", MRACAgent()),
            ("unhedged", MRACAgent(saturation_threshold=None)),
        )
    }
    fell = {name: bool(run.episodes[0].metrics["fell"]) for name, run in runs.items()}
    assert fell == {"lqr": False, "mrac": False, "unhedged": True}


def test_refuses_a_bad_threshold() -> None:
    with pytest.raises(ValueError, match="saturation_threshold must be finite and > 0"):
        MRACAgent(saturation_threshold=0.0)
