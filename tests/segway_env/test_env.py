"""SegwayEnv: API conformance (Gymnasium and SB3 checkers), determinism, options, disturbances, errors."""

from __future__ import annotations

import pickle
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import segway_env
from segway_env import MassStep, Push, RandomPushes, SegwayEnv, SegwayParams, StepReference

IDS = ["Segway-v0", "SegwayMeasured-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_without_warnings(env_id: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=r".*Segway\w*-v0 is out of date")  # v1 exists; v0 is not deprecated
        gym_check_env(gym.make(env_id).unwrapped)


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env_without_warnings(env_id: str) -> None:
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=r".*Segway\w*-v0 is out of date")  # v1 exists; v0 is not deprecated
        check_env(gym.make(env_id), warn=True)


def test_registration_and_prefixed_id() -> None:
    assert gym.spec("Segway-v0").max_episode_steps == segway_env.MAX_EPISODE_STEPS == 1000
    env = gym.make("segway_env:SegwayMeasured-v0")
    assert env.observation_space.shape == (4,)
    assert gym.make("Segway-v0").observation_space.shape == (6,)


@pytest.mark.parametrize("env_id", IDS)
def test_seeded_rollouts_are_bit_identical(env_id: str, seeded_rollout: Any) -> None:
    obs_a, rew_a = seeded_rollout(gym.make(env_id), seed=11)
    obs_b, rew_b = seeded_rollout(gym.make(env_id), seed=11)
    obs_c, _ = seeded_rollout(gym.make(env_id), seed=12)
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rew_a, rew_b)
    assert not np.array_equal(obs_a, obs_c)


@pytest.mark.parametrize("env_id", IDS)
def test_observation_always_inside_space_even_after_falls(env_id: str, falls_with_observations_in_space: Any) -> None:
    env = gym.make(env_id)
    assert falls_with_observations_in_space(env, 600) > 3


def test_random_actions_fall_and_pay_the_penalty() -> None:
    env = gym.make("Segway-v0")
    env.reset(seed=1)
    total, terminated, steps = 0.0, False, 0
    while not terminated:
        _, reward, terminated, truncated, info = env.step(np.array([1.0], dtype=np.float32))
        total += float(reward)
        steps += 1
        assert not truncated
    assert steps < 200
    assert total < -100.0
    assert abs(info["state"][2]) > 0.6 or abs(info["state"][0]) > 5.0


def test_time_limit_truncates_at_1000_steps_with_a_balancing_controller() -> None:
    """A continuous LQR on the env's own weights (not a shipped agent) keeps the rider up for 10 s."""
    import control as ct

    from segway_env.dynamics import linearize

    env = gym.make("Segway-v0", rider_mass_range=None)
    weights = env.unwrapped.weights  # type: ignore[attr-defined]
    A, B = linearize()
    K, _, _ = ct.lqr(A, B, weights.state_matrix, weights.input_matrix(500.0))
    gain = -np.asarray(K)[0] / 500.0
    obs, _ = env.reset(seed=0, options={"reference": "step"})
    steps = 0
    while True:
        err = np.array([obs[0] - obs[4], obs[1] - obs[5], obs[2], obs[3]])
        obs, _, terminated, truncated, info = env.step(np.array([gain @ err], dtype=np.float32))
        steps += 1
        if terminated or truncated:
            break
    assert truncated and not terminated and steps == 1000
    assert info["state"][0] == pytest.approx(1.0, abs=0.02)


def test_info_contents() -> None:
    env = gym.make("Segway-v0")
    _, info = env.reset(seed=3, options={"rider_mass": 77.0, "reference": "step"})
    assert info["rider_mass"] == 77.0 and info["reference"] == 1.0
    _, reward, _, _, info = env.step(np.array([0.5], dtype=np.float32))
    assert info["force"] == pytest.approx(250.0)
    assert set(info["cost"]) == {"position", "velocity", "tilt", "tilt_rate", "effort"}
    assert reward == pytest.approx(-0.01 * sum(info["cost"].values()))
    assert info["state"].dtype == np.float64 and info["state"].shape == (4,)
    assert info["time"] == pytest.approx(0.01)


def test_action_clipping_and_force_limit() -> None:
    env = gym.make("Segway-v0", force_limit=120.0)
    env.reset(seed=0)
    assert env.step(np.array([3.0], dtype=np.float32))[4]["force"] == pytest.approx(120.0)
    env = gym.make("Segway-v0")
    env.reset(seed=0)
    assert env.step(np.array([-7.0], dtype=np.float32))[4]["force"] == pytest.approx(-500.0)


def test_actuation_delay_shifts_the_applied_force() -> None:
    env = gym.make("Segway-v0", actuation_delay=2)
    env.reset(seed=0)
    forces = [env.step(np.array([a], dtype=np.float32))[4]["force"] for a in (0.1, 0.2, 0.3, 0.4)]
    assert forces == pytest.approx([0.0, 0.0, 50.0, 100.0])


def test_mass_step_changes_the_plant_mid_episode() -> None:
    env = gym.make("Segway-v0", mass_step=MassStep(time=0.05, delta=30.0), rider_mass_range=None)
    env.reset(seed=0)
    masses = [env.step(np.zeros(1, dtype=np.float32))[4]["rider_mass"] for _ in range(8)]
    assert masses[:5] == [100.0] * 5 and masses[5:] == [130.0] * 3
    with pytest.raises(ValueError, match=r"mass_step\.delta=-200\.0 kg would make the rider mass"):
        gym.make("Segway-v0", mass_step=MassStep(1.0, -200.0)).reset(seed=0)


def test_deterministic_push_acts_at_the_rider() -> None:
    push = Push(time=0.02, force=80.0, duration=0.03)
    env = gym.make("Segway-v0", pushes=[push], rider_mass_range=None, initial_state_scale=0.0)
    env.reset(seed=0, options={"reference": StepReference(0.0)})
    pushes, tilts = [], []
    for _ in range(8):
        _, _, _, _, info = env.step(np.zeros(1, dtype=np.float32))
        pushes.append(info["push"])
        tilts.append(info["state"][2])
    assert pushes == [0.0, 0.0, 80.0, 80.0, 80.0, 0.0, 0.0, 0.0]
    assert tilts[1] == 0.0 and tilts[4] > 0.0  # a forward push at the rider tilts it forward


def test_push_schedule_says_until_when_its_force_holds() -> None:
    """Querying only at valid_until gives every period's force, with the same random draws."""
    from segway_env.disturbances import PushSchedule

    spec, times = RandomPushes(rate=5.0, force_range=(10.0, 20.0), duration=0.15), 0.01 * np.arange(2000)
    every = PushSchedule(spec, np.random.default_rng(3))
    forces = [every.force(float(t)) for t in times]
    sparse, held, until, queries = PushSchedule(spec, np.random.default_rng(3)), 0.0, -np.inf, 0
    for t, f in zip(times, forces, strict=True):
        if t >= until:
            held, until, queries = sparse.force(float(t)), sparse.valid_until, queries + 1
            assert until > t
        assert held == f
    assert 100 < queries < 250  # about 100 pushes in 20 s: a start and an end each, fewer where they overlap
    assert PushSchedule([Push(0.5, 30.0, 0.2)], np.random.default_rng(0)).force(0.6) == 30.0


def test_random_pushes_are_seeded() -> None:
    def pushes(seed: int) -> list[float]:
        env = gym.make("Segway-v0", pushes=RandomPushes(rate=5.0, force_range=(10.0, 20.0)))
        env.reset(seed=seed, options={"initial_state": [0.0] * 4})
        first = [env.step(np.zeros(1, dtype=np.float32))[4]["push"] for _ in range(10)]
        # the rider falls early: read the rest of the episode's seeded schedule (1000 periods) directly
        schedule = env.unwrapped._push_schedule  # type: ignore[attr-defined]
        return first + [schedule.force(0.01 * k) for k in range(10, 1000)]

    a, b = pushes(4), pushes(4)
    assert a == b
    # 5 pushes/s of 0.1 s: about half the periods carry a push; overlapping pushes add up.
    active = [p for p in a if p != 0.0]
    assert 250 < len(active) < 550
    assert max(abs(p) for p in active) <= 60.0 and min(abs(p) for p in active) >= 0.0
    assert any(10.0 <= abs(p) <= 20.0 for p in active)
    assert a != pushes(5)


def test_measured_noise_statistics() -> None:
    env = gym.make("SegwayMeasured-v0", sensor_noise_std=(0.01, 0.02))
    obs, info = env.reset(seed=0)
    residuals = []
    for _ in range(400):
        residuals.append(obs[:2] - info["state"][[0, 2]])
        obs, _, terminated, _, info = env.step(np.zeros(1, dtype=np.float32))
        if terminated:
            obs, info = env.reset()
    std = np.std(np.array(residuals), axis=0)
    np.testing.assert_allclose(std, [0.01, 0.02], rtol=0.15)
    env = gym.make("Segway-v0")
    obs, info = env.reset(seed=0)
    np.testing.assert_array_equal(obs[:4], info["state"].astype(np.float32))


def test_rider_mass_drawn_in_range_and_seeded() -> None:
    env = gym.make("Segway-v0", rider_mass_range=(70.0, 90.0))
    masses = [env.reset(seed=s)[1]["rider_mass"] for s in range(30)]
    assert all(70.0 <= m <= 90.0 for m in masses) and len(set(masses)) == 30
    assert env.reset(seed=3)[1]["rider_mass"] == masses[3]
    assert gym.make("Segway-v0", rider_mass_range=None).reset(seed=0)[1]["rider_mass"] == 100.0


def test_custom_params_are_used() -> None:
    env = gym.make("Segway-v0", params=SegwayParams(M=20.0, m=90.0), rider_mass_range=None)
    env.reset(seed=0)
    assert env.unwrapped.rider_mass == 90.0  # type: ignore[attr-defined]


def test_pickling_keeps_the_episode() -> None:
    env = gym.make("Segway-v0")
    env.reset(seed=5)
    env.step(np.array([0.1], dtype=np.float32))
    clone = pickle.loads(pickle.dumps(env))
    a = env.step(np.array([0.2], dtype=np.float32))
    b = clone.step(np.array([0.2], dtype=np.float32))
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1]


def test_rgb_array_frame() -> None:
    pytest.importorskip("pygame")
    env = gym.make("Segway-v0", render_mode="rgb_array")
    env.reset(seed=0, options={"initial_state": [1.0, 0.0, 0.3, 0.0]})
    frame = env.render()
    assert frame.shape == (400, 800, 3) and frame.dtype == np.uint8
    # the rider (orange) is drawn, tilted towards +x: more orange pixels right of the cart's column
    orange = (frame[..., 0] > 180) & (frame[..., 1] > 90) & (frame[..., 1] < 150) & (frame[..., 2] < 90)
    cols = np.nonzero(orange)[1]
    assert orange.sum() > 500 and np.median(cols) > 400 + 1.0 * 800 / 11
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_force": -1.0}, "max_force must be a finite number > 0, got -1.0"),
        ({"dt": 0.0}, "dt must be a finite number > 0"),
        ({"substeps": 0}, "substeps must be an integer >= 1"),
        ({"observe": "camera"}, "observe must be 'state' or 'measured'"),
        ({"reference": "ramp"}, "reference must be one of"),
        ({"rider_mass_range": (140.0, 60.0)}, "low <= high"),
        ({"sensor_noise_std": (0.1, 0.1, 0.1)}, "sensor_noise_std must be a float or 4 floats"),
        ({"sensor_noise_std": -0.1}, "sensor_noise_std must be finite and >= 0"),
        ({"actuation_delay": -1}, "actuation_delay must be an integer >= 0"),
        ({"render_mode": "ascii"}, "render_mode must be one of"),
        ({"fall_penalty": float("nan")}, "fall_penalty must be finite"),
    ],
)
def test_bad_constructor_arguments(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SegwayEnv(**kwargs)  # type: ignore[arg-type]


def test_unknown_constructor_keyword_is_an_error() -> None:
    with pytest.raises(TypeError, match="max_forse"):
        gym.make("Segway-v0", max_forse=300.0)


def test_bad_params_type() -> None:
    with pytest.raises(TypeError, match="params must be a SegwayParams"):
        SegwayEnv(params={"m": 3.0})  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"rider_mas": 80.0}, r"unknown reset option\(s\) \['rider_mas'\]; allowed options are"),
        ({"rider_mass": -3.0}, r"options\['rider_mass'\] must be a finite number > 0, got -3.0 kg"),
        ({"initial_state": [0.0, 0.0]}, r"options\['initial_state'\] must be 4 finite floats"),
        ({"initial_state": [0.0, 0.0, float("nan"), 0.0]}, r"must be 4 finite floats"),
        ({"initial_state": [0.0, 0.0, 1.0, 0.0]}, r"outside the episode's domain"),
        ({"reference": "ramp"}, "reference must be one of"),
    ],
)
def test_bad_reset_options(options: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        gym.make("Segway-v0").reset(seed=0, options=options)


@pytest.mark.parametrize(
    ("action", "match"),
    [
        (np.array([np.nan], dtype=np.float32), "action must be finite"),
        (np.array([np.inf], dtype=np.float32), "action must be finite"),
        (np.array([0.1, 0.2], dtype=np.float32), r"action must have shape \(1,\), got \(2,\)"),
        (np.float32(0.1), r"action must have shape \(1,\), got \(\)"),
    ],
)
def test_bad_actions(action: np.ndarray, match: str) -> None:
    env = SegwayEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)
