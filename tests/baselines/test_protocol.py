"""Every classical agent satisfies SB3's ``PolicyPredictor`` protocol, batched like a vector env."""

from __future__ import annotations

import inspect
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import baselines
from baselines import Agent, MPCAgent, PIDAgent
from tests.baselines.conftest import AGENT_CLASSES


def test_agent_is_the_sb3_protocol() -> None:
    from stable_baselines3.common.type_aliases import PolicyPredictor

    ours = inspect.signature(Agent.predict, eval_str=True)
    assert ours == inspect.signature(PolicyPredictor.predict, eval_str=True)
    assert list(ours.parameters) == ["self", "observation", "state", "episode_start", "deterministic"]


def test_exports() -> None:
    for name in ("Agent", "LQRAgent", "ObserverLQRAgent", "MRACAgent", "PIDAgent"):
        assert name in baselines.__all__
        assert hasattr(baselines, name)


@pytest.mark.parametrize("cls", AGENT_CLASSES, ids=lambda c: c.__name__)
def test_class_attributes(cls: type) -> None:
    assert cls.env_id in ("Segway-v0", "SegwayMeasured-v0")
    assert isinstance(cls.name, str) and cls.name
    env = gym.make(cls.env_id)
    assert env.observation_space.shape == (len(cls.obs_names),)


def test_observer_runs_on_the_measured_env() -> None:
    assert baselines.ObserverLQRAgent.env_id == "SegwayMeasured-v0"
    assert baselines.LQRAgent.env_id == "Segway-v0"


def test_satisfies_protocol_and_shapes(agent: Any) -> None:
    assert isinstance(agent, Agent)
    env = gym.make(agent.env_id)
    obs, _ = env.reset(seed=1)
    single, state = agent.predict(obs)
    assert single.shape == (1,) and single.dtype == np.float32
    batch = np.stack([obs, obs, obs])
    actions, state = agent.predict(batch)
    assert actions.shape == (3, 1) and actions.dtype == np.float32
    assert np.all(np.abs(actions) <= 1.0)
    np.testing.assert_allclose(actions[0], single)
    if state is not None:
        assert isinstance(state, tuple) and all(s.shape[0] == 3 for s in state)


def test_actions_are_clipped(agent: Any) -> None:
    obs = np.zeros(agent.obs_dim)
    obs[0] = 4.0  # 4 m behind a zero reference: the linear law asks for far more than max_force
    if isinstance(agent, PIDAgent | MPCAgent):
        # The PID's lean limit bounds the position loop's ask, the MPC's governor a far target's; a tilt is not.
        obs = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    if agent.env_id == "SegwayMeasured-v0":
        state = (np.array([[4.0, 0.0, 0.0, 0.0, 0.0]]),)  # [x, ẋ, θ, θ̇, d]
        action, _ = agent.predict(obs[None, :], state=state)
    else:
        action, _ = agent.predict(obs[None, :])
    assert np.all(np.abs(action) <= 1.0)
    assert abs(float(action[0, 0])) == pytest.approx(1.0)


def _make_envs(env_id: str, masses: list[float]) -> list[gym.Env[Any, Any]]:
    return [gym.make(env_id, rider_mass_range=None) for _ in masses]


def test_batched_predict_equals_row_by_row(agent: Any) -> None:
    """Three envs with different riders, one reset mid-way: batch and per-row calls agree at every step."""
    masses = [60.0, 80.0, 110.0]
    envs = _make_envs(agent.env_id, masses)
    obs = np.stack(
        [
            env.reset(seed=i, options={"rider_mass": m, "reference": "sine"})[0]
            for i, (env, m) in enumerate(zip(envs, masses, strict=True))
        ]
    )
    batch_state = None
    row_states: list[Any] = [None, None, None]
    starts = np.ones(3, dtype=bool)
    for k in range(150):
        actions, batch_state = agent.predict(obs, state=batch_state, episode_start=starts)
        for i in range(3):
            a_i, row_states[i] = agent.predict(obs[i], state=row_states[i], episode_start=starts[i : i + 1])
            np.testing.assert_allclose(actions[i], a_i, rtol=1e-6, atol=1e-7)
        starts = np.zeros(3, dtype=bool)
        new_obs = []
        for i, env in enumerate(envs):
            o, _, terminated, _, _ = env.step(actions[i])
            if k == 70 and i == 1:  # restart row 1 by hand
                o, _ = env.reset(seed=7, options={"rider_mass": masses[i], "reference": "step"})
                starts[i] = True
            assert not terminated
            new_obs.append(o)
        obs = np.stack(new_obs)


def test_episode_start_resets_only_its_rows(agent: Any) -> None:
    # A light rider from a large tilt: MRAC adapts and MPC's force limit is active, so memory matters.
    env = gym.make(agent.env_id, rider_mass_range=None)
    options = {"reference": "step", "rider_mass": 40.0, "initial_state": [0.0, 0.0, 0.3, 0.0]}
    obs, _ = env.reset(seed=3, options=options)
    state = None
    for _ in range(50):
        action, state = agent.predict(obs, state=state)
        obs, *_ = env.step(action)
    if state is None:
        return  # memoryless agent: nothing to reset
    pair = np.stack([obs, obs])
    carried = tuple(np.concatenate([s, s]) for s in state)
    reset_pair, _ = agent.predict(pair, state=carried, episode_start=np.array([True, False]))
    fresh, _ = agent.predict(obs)
    kept, _ = agent.predict(obs, state=state)
    np.testing.assert_allclose(reset_pair[0], fresh, rtol=1e-6)
    np.testing.assert_allclose(reset_pair[1], kept, rtol=1e-6)
    if agent.name == "MPC":
        return  # its memory is the QP's warm start: the (unique) optimum does not depend on it
    assert not np.allclose(fresh, kept), "50 steps of memory should change the action"


def test_bad_observations_are_refused(agent: Any) -> None:
    with pytest.raises(ValueError, match=r"observation must have shape"):
        agent.predict(np.zeros(agent.obs_dim + 1))
    with pytest.raises(ValueError, match=r"observation must have shape"):
        agent.predict(np.zeros((2, 3, agent.obs_dim)))
    bad = np.zeros(agent.obs_dim)
    bad[0] = np.nan
    with pytest.raises(ValueError, match="observation must be finite"):
        agent.predict(bad)
    with pytest.raises(TypeError, match="observation must be an array"):
        agent.predict({"obs": np.zeros(agent.obs_dim)})
    with pytest.raises(ValueError, match="episode_start"):
        agent.predict(np.zeros((2, agent.obs_dim)), episode_start=np.array([True, False, True]))


def test_bad_state_is_refused(agent: Any) -> None:
    obs = np.zeros((2, agent.obs_dim))
    _, state = agent.predict(obs)
    if state is None:
        return
    with pytest.raises(ValueError, match="state must be the tuple"):
        agent.predict(obs, state=list(state))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"state\[0\] must have shape"):
        agent.predict(np.zeros((3, agent.obs_dim)), state=state)


def test_sb3_evaluate_policy_runs(agent: Any) -> None:
    """SB3's own evaluator runs the agent on two vectorised envs and keeps the rider up."""
    vec = DummyVecEnv(
        [lambda: Monitor(gym.make(agent.env_id, max_episode_steps=200, reference="step")) for _ in range(2)]
    )
    vec.seed(0)
    rewards, lengths = evaluate_policy(agent, vec, n_eval_episodes=4, return_episode_rewards=True)
    assert len(rewards) == 4
    assert all(length == 200 for length in lengths), "no episode may end in a fall"
    assert all(-50.0 < r < 0.0 for r in rewards)
