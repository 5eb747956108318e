"""The batched runner: per-episode seeds, lockstep equals one-by-one, agent state handling, bad actions."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from eval_test_agents import ConstantAgent, CountingAgent, GainAgent

from eval.runner import ScenarioNotApplicable, make_env, run_scenario
from eval.scenarios import EpisodeSpec, Scenario, get_scenario, scenario_with_episodes
from segway_env import StepReference


def _short(name: str, n: int = 3, duration: float = 1.0) -> Scenario:
    s = scenario_with_episodes(get_scenario(name), n)
    return Scenario(s.name, s.version, s.description, s.episodes, duration, s.env_kwargs, s.observe_kwargs)


def test_every_episode_is_reset_with_its_own_seed() -> None:
    scen = _short("noise", 4)
    run = run_scenario(GainAgent(), scen)
    starts = []
    for ep in run.episodes:
        env = make_env("Segway-v0", scen, ep.spec)
        _, info = env.reset(seed=ep.spec.seed, options=ep.spec.reset_options())
        np.testing.assert_array_equal(ep.trajectory.state[0], info["state"])
        starts.append(tuple(info["state"]))
    assert len(set(starts)) == len(starts), "distinct seeds must give distinct initial states"
    assert [e.spec.seed for e in run.episodes] == [s.seed for s in scen.episodes]


def test_changing_one_seed_changes_only_that_episode() -> None:
    scen = _short("push", 3)
    base = run_scenario(GainAgent(), scen)
    eps = list(scen.episodes)
    eps[1] = EpisodeSpec(eps[1].seed + 777, eps[1].rider_mass, eps[1].reference, eps[1].condition)
    changed = run_scenario(GainAgent(), scen, episodes=eps)
    assert base.episodes[0].metrics == changed.episodes[0].metrics
    assert base.episodes[2].metrics == changed.episodes[2].metrics
    assert base.episodes[1].metrics["J"] != changed.episodes[1].metrics["J"]


def test_lockstep_batch_equals_one_episode_at_a_time() -> None:
    scen = _short("mass-sweep", 1, duration=2.0)
    batched = run_scenario(GainAgent(), scen)
    for ep, res in zip(scen.episodes, batched.episodes, strict=True):
        alone = run_scenario(GainAgent(), scen, episodes=[ep]).episodes[0]
        np.testing.assert_array_equal(alone.trajectory.state, res.trajectory.state)
        assert alone.metrics == res.metrics


def test_finished_rows_stay_aligned_for_a_stateful_agent() -> None:
    # One episode falls almost at once, the other survives: the survivor's memory must keep counting.
    fall = EpisodeSpec(0, 100.0, StepReference(0.0), "falls", initial_state=(0.0, 0.0, 0.59, 3.0))
    stay = EpisodeSpec(1, 100.0, StepReference(0.0), "stays", initial_state=(0.0, 0.0, 0.0, 0.0))
    scen = Scenario("mixed", 1, "one falls", (fall, stay), duration=0.5)
    seen: list[Any] = []

    class Spy(CountingAgent):
        def predict(
            self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
        ) -> Any:
            seen.append(
                (None if state is None else np.asarray(state).copy(), np.asarray(episode_start).copy(), deterministic)
            )
            return super().predict(observation, state, episode_start, deterministic)

    run = run_scenario(Spy(), scen)
    assert run.episodes[0].metrics["fell"] is True and run.episodes[1].metrics["fell"] is False
    assert seen[0][0] is None and seen[0][1].tolist() == [True, True]
    assert all(s[1].tolist() == [False, False] for s in seen[1:])
    assert all(s[2] is True for s in seen)
    assert seen[-1][0][1] == len(seen) - 1  # the survivor's counter ran through every period
    assert run.episodes[1].trajectory.steps == 50


def test_wrong_action_shape_is_a_clear_error() -> None:
    class Bad(ConstantAgent):
        def predict(
            self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
        ) -> Any:
            return np.zeros((np.asarray(observation).shape[0], 3), np.float32), None

    with pytest.raises(ValueError, match=r"returned actions of shape \(3, 3\) for 3 observations"):
        run_scenario(Bad(0.0), _short("step", 3))


def test_measured_agents_get_the_measured_env_and_its_noise() -> None:
    scen = _short("noise", 1)
    env = make_env("SegwayMeasured-v0", scen, scen.episodes[0])
    assert env.observation_space.shape == (4,)
    inner: Any = env.unwrapped
    np.testing.assert_allclose(inner.sensor_noise_std, np.array([0.01, 0.004]))
    assert isinstance(env, gym.wrappers.TimeLimit) and env.spec is not None and env.spec.max_episode_steps == 100
    run = run_scenario(ConstantAgent(0.0, env_id="SegwayMeasured-v0"), scen)
    assert run.env_id == "SegwayMeasured-v0"


def test_unsupported_observation_is_not_applicable() -> None:
    s = get_scenario("step")
    only_measured = Scenario(s.name, s.version, s.description, s.episodes[:1], 1.0, observes=("measured",))
    with pytest.raises(ScenarioNotApplicable, match="supports observations"):
        run_scenario(GainAgent(), only_measured)


def test_scenario_data_is_validated() -> None:
    s = get_scenario("step")
    with pytest.raises(ValueError, match="observes must be a non-empty tuple"):
        Scenario(s.name, 1, "", s.episodes, observes=("states",))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="repeats a"):
        Scenario(s.name, 1, "", (s.episodes[0], s.episodes[0]))
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        EpisodeSpec(-1, 100.0, StepReference(), "c")
    with pytest.raises(ValueError, match="rider_mass must be a finite mass > 0 kg"):
        EpisodeSpec(0, 0.0, StepReference(), "c")
    with pytest.raises(ValueError, match="episodes_per_condition must be >= 1"):
        scenario_with_episodes(s, 0)
    more = scenario_with_episodes(s, 3)
    assert [e.seed for e in more.episodes] == [s.episodes[0].seed + i for i in range(3)]
    assert more.version == s.version


@pytest.mark.parametrize("name", ["push", "noise", "mass-step", "delay"])
def test_vector_env_rows_equal_single_envs(name: str) -> None:
    # Random pushes, sensor noise, a per-episode mass step (two env configurations), a delay line.
    scen = _short(name, 2, duration=3.0)
    for agent in (GainAgent(), ConstantAgent(0.0, env_id="SegwayMeasured-v0")):
        fast = run_scenario(agent, scen)
        slow = run_scenario(agent, scen, vectorize=False)
        for a, b in zip(fast.episodes, slow.episodes, strict=True):
            np.testing.assert_array_equal(a.trajectory.state, b.trajectory.state)
            np.testing.assert_array_equal(a.trajectory.cost_rate, b.trajectory.cost_rate)
            assert a.metrics == b.metrics or all(
                x == y or (isinstance(x, float) and np.isnan(x) and np.isnan(y))
                for x, y in zip(a.metrics.values(), b.metrics.values(), strict=True)
            )


def test_non_finite_actions_are_a_clear_error() -> None:
    with pytest.raises(ValueError, match="non-finite actions"):
        run_scenario(ConstantAgent(float("nan")), _short("step", 1))
