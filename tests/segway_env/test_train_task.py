"""SegwayTrain-v0: checkers, return = 10 (100 − J) fall or not, and falling never pays under exploration."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from numpy.typing import NDArray

import segway_env  # noqa: F401 - registers the ids
from segway_env import StepReference
from segway_env.train_task import ALIVE_BONUS, TRAIN_REWARD_SCALE


def _v0_observation(features: NDArray[Any]) -> NDArray[np.float32]:
    """``[x, ẋ, θ, θ̇, r, ṙ]`` from ``v1_features``' ``[x − r, ẋ − ṙ, θ, θ̇, ṙ, x]``."""
    e, ed, th, thd, rd, x = (float(v) for v in features)
    return np.array([x, ed + rd, th, thd, x - e, rd], dtype=np.float32)


def _episode(env: Any, seed: int, policy: Any, options: dict[str, Any] | None = None) -> tuple[float, float, int]:
    """Return, J (eval.metrics: cost plus the fall charge for the lost periods) and periods run."""
    from eval.metrics import FALL_COST_RATE

    obs, _ = env.reset(seed=seed, options=options)
    total, cost, steps, done = 0.0, 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        cost += 0.01 * sum(info["cost"].values())
        steps += 1
        done = terminated or truncated
    return total, cost + (1000 - steps) * 0.01 * FALL_COST_RATE, steps


@pytest.mark.parametrize("reward", ["alive", "exp"])
@pytest.mark.parametrize("randomise", [False, True])
def test_gymnasium_and_sb3_checkers_pass(randomise: bool, reward: str) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make("SegwayTrain-v0", randomise=randomise, reward=reward)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_checker.check_env(env.unwrapped)
    assert env.unwrapped.observation_space == gym.make("Segway-v1").observation_space


def test_the_alive_bonus_is_the_evaluators_fall_charge() -> None:
    from eval.metrics import FALL_COST_RATE

    assert ALIVE_BONUS == FALL_COST_RATE
    assert TRAIN_REWARD_SCALE * 0.01 * ALIVE_BONUS == pytest.approx(1.0)


@pytest.mark.parametrize("fall", [True, False])
def test_the_return_is_ten_times_100_minus_j_fall_or_not(fall: bool) -> None:
    """G = reward_scale (b N dt − J): a fall is charged by the bonus it forgoes, not by a terminal reward."""
    from baselines import LQRAgent

    env = gym.make("SegwayTrain-v0", randomise=False, reference=StepReference(1.0))
    lqr = LQRAgent()
    if fall:
        total, j, steps = _episode(env, 0, lambda o: np.zeros(1, np.float32), {"initial_state": [0, 0, 0.3, 1.0]})
        assert steps < 1000
    else:
        total, j, steps = _episode(env, 0, lambda o: lqr.predict(_v0_observation(o))[0])
        assert steps == 1000
    assert total == pytest.approx(TRAIN_REWARD_SCALE * (ALIVE_BONUS * 10.0 - j), rel=1e-9)


def test_the_observation_is_segway_v1s() -> None:
    v1 = gym.make("Segway-v1", reference=StepReference(1.0), rider_mass_range=None)
    train = gym.make("SegwayTrain-v0", randomise=False, reference=StepReference(1.0), rider_mass_range=None)
    o1, _ = v1.reset(seed=10_000)
    ot, _ = train.reset(seed=10_000)
    assert np.array_equal(o1, ot)
    for _ in range(50):
        a = np.array([0.1], dtype=np.float32)
        assert np.array_equal(v1.step(a)[0], train.step(a)[0])


def _lqr_beats_letting_it_fall(env: Any, sigma: float, first_seed: int) -> None:
    """On 12 training episodes from ``first_seed``: the LQR plus N(0, σ²) action noise out-earns a = 0."""
    from baselines import LQRAgent

    lqr = LQRAgent()
    rng = np.random.default_rng(first_seed)

    def noisy(o: NDArray[Any]) -> NDArray[np.float32]:
        a = lqr.predict(_v0_observation(o))[0] + sigma * rng.standard_normal(1)
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    for seed in range(first_seed, first_seed + 12):
        fallen, _, _ = _episode(env, seed, lambda o: np.zeros(1, np.float32))
        tracked, _, _ = _episode(env, seed, noisy)
        assert tracked > fallen, (seed, tracked, fallen)


@pytest.mark.parametrize("sigma", [0.135, 0.37])
def test_letting_it_fall_never_beats_the_lqr_under_exploration_noise(sigma: float) -> None:
    """a = 0 against the LQR plus Gaussian action noise of PPO's initial std (e^-2) and of e^-1, training episodes.

    Under Segway-v1's default fall penalty an LQR with σ 0.37 lost to a = 0 in every episode; here a
    fall forgoes the bonus of the time it cuts off, and staying up pays ``b − c > 0`` per s.
    """
    _lqr_beats_letting_it_fall(gym.make("SegwayTrain-v0"), sigma, 1_000_000)  # references and families


def test_bad_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="alive_bonus"):
        gym.make("SegwayTrain-v0", alive_bonus=0.0)
    with pytest.raises(ValueError, match="reward_scale"):
        gym.make("SegwayTrain-v0", reward_scale=float("nan"))
    with pytest.raises(ValueError, match="training_references"):
        from segway_env.formulation import TrainingReferences

        gym.make("SegwayTrain-v0", reference=StepReference(1.0), training_references=TrainingReferences())


def test_the_exp_reward_is_exp_minus_the_cost_rate_in_0_1() -> None:
    """reward="exp": r_k = exp(−c_k) per period, c_k the evaluator's cost rate; a fall simply ends the rewards."""
    env = gym.make("SegwayTrain-v0", reward="exp", randomise=False, reference=StepReference(1.0))
    env.reset(seed=0, options={"initial_state": [0, 0, 0.3, 1.0]})
    done, steps = False, 0
    while not done:
        _, r, terminated, truncated, info = env.step(np.zeros(1, np.float32))
        reward = float(r)
        assert 0.0 < reward <= 1.0
        assert reward == pytest.approx(np.exp(-sum(info["cost"].values())), rel=1e-9)
        steps += 1
        done = terminated or truncated
    assert terminated and steps < 1000


@pytest.mark.parametrize("sigma", [0.135, 0.37])
def test_letting_it_fall_never_beats_the_lqr_on_the_exp_reward(sigma: float) -> None:
    """The exp(−c) form under the same exploration noise, training references and disturbance families."""
    _lqr_beats_letting_it_fall(gym.make("SegwayTrain-v0", reward="exp"), sigma, 1_000_100)


def test_the_exp_reward_is_validated() -> None:
    with pytest.raises(ValueError, match="reward must be one of"):
        gym.make("SegwayTrain-v0", reward="quadratic")
    with pytest.raises(ValueError, match="reward='exp' takes no alive_bonus"):
        gym.make("SegwayTrain-v0", reward="exp", reward_scale=1.0)


def test_start_margin_draws_only_recoverable_starts() -> None:
    """Every episode starts inside f · θ_lim of its own rider mass and force; the draws replay under a seed."""
    env = gym.make("SegwayTrain-v0", start_margin=0.9, disable_env_checker=True)
    free = gym.make("SegwayTrain-v0", disable_env_checker=True)
    task = env.unwrapped
    ratios, doomed = [], 0
    for i in range(300):
        _, info = env.reset(seed=2_000_000 + i)
        ratios.append(abs(float(info["state"][2])) / task._tilt_limit())  # type: ignore[attr-defined]
        _, free_info = free.reset(seed=2_000_000 + i)
        doomed += abs(float(free_info["state"][2])) >= 0.9 * free.unwrapped._tilt_limit()  # type: ignore[attr-defined]
    assert max(ratios) < 0.9
    assert doomed > 0  # without the margin some draws do start beyond it, so the test could fail
    again = [env.reset(seed=2_000_000 + i)[1]["state"][2] for i in range(20)]
    first = [gym.make("SegwayTrain-v0", start_margin=0.9).reset(seed=2_000_000 + i)[1]["state"][2] for i in range(20)]
    assert again == first


@pytest.mark.parametrize("margin", [0.0, 1.5, float("nan"), True])
def test_start_margin_is_validated(margin: Any) -> None:
    with pytest.raises(ValueError, match="start_margin must be a fraction"):
        gym.make("SegwayTrain-v0", start_margin=margin)


def test_training_references_from_a_dict() -> None:
    """A YAML recipe's dict of some TrainingReferences fields; unknown fields are named."""
    env = gym.make("SegwayTrain-v0", training_references={"tilt_probability": 1.0, "tilt": [0.2, 0.25]})
    tilts = [abs(env.reset(seed=2_100_000 + i)[1]["state"][2]) for i in range(20)]
    assert min(tilts) >= 0.2 and max(tilts) <= 0.25
    with pytest.raises(ValueError, match=r"unknown fields \['tilt_prob'\]"):
        gym.make("SegwayTrain-v0", training_references={"tilt_prob": 0.3})


@pytest.mark.parametrize("randomise", [False, True])
def test_the_residual_task_passes_both_checkers(randomise: bool) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make("SegwayTrain-v0", randomise=randomise, residual="lqr-ff", residual_scale=0.5)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_checker.check_env(env.unwrapped)


def test_a_zero_residual_is_lqr_ff_and_the_action_moves_it_by_the_scale() -> None:
    """With ``a = 0`` the residual task replays lqr-ff's episode on the plain task, noise family included."""
    from baselines import LQRFeedForwardAgent

    lqr_ff = LQRFeedForwardAgent()
    plain = gym.make("SegwayTrain-v0")
    residual = gym.make("SegwayTrain-v0", residual="lqr-ff", residual_scale=0.5)
    for seed in range(1_000_000, 1_000_004):
        obs, _ = plain.reset(seed=seed)
        mirror, _ = residual.reset(seed=seed)
        for _ in range(200):
            action, _ = lqr_ff.predict(_v0_observation(obs))
            obs, reward, terminated, truncated, _ = plain.step(action)
            mirror, mirror_reward, *_, info = residual.step(np.zeros(1, dtype=np.float32))
            np.testing.assert_allclose(mirror, obs, atol=1e-4)
            assert mirror_reward == pytest.approx(reward, abs=1e-4)
            if terminated or truncated:
                break
    nominal = gym.make("SegwayTrain-v0", randomise=False, residual="lqr-ff", residual_scale=0.5)
    max_force = nominal.unwrapped._base().config.max_force
    for action in (0.2, -1.0):
        obs, _ = nominal.reset(seed=1_000_010)
        base = float(nominal.unwrapped.residual.base_action(obs))
        *_, info = nominal.step(np.array([action], dtype=np.float32))
        assert info["base_action"] == pytest.approx(base)
        assert info["force"] == pytest.approx(np.clip(base + 0.5 * action, -1, 1) * max_force, rel=1e-5)


def test_bad_residual_settings_are_named() -> None:
    with pytest.raises(ValueError, match="residual must be one of"):
        gym.make("SegwayTrain-v0", residual="mpc")
    with pytest.raises(ValueError, match="residual_scale"):
        gym.make("SegwayTrain-v0", residual="lqr-ff", residual_scale=2.0)
    with pytest.raises(ValueError, match="needs residual='lqr-ff'"):
        gym.make("SegwayTrain-v0", residual_scale=0.5)
    with pytest.raises(ValueError, match="needs observe='state'"):
        gym.make("SegwayTrain-v0", observe="measured", residual="lqr-ff")
