"""Segway-v1 / SegwayMeasured-v1: checkers, the v0 equivalence the evaluator relies on, reward, references."""

from __future__ import annotations

import subprocess
import sys
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import segway_env
from segway_env import MassStep, RandomPushes, SineReference, StepReference
from segway_env.formulation import DEFAULT_FALL_PENALTY, TrainingReferences, v1_features
from segway_env.references import ShiftedReference

IDS = [("Segway-v1", "Segway-v0", "state"), ("SegwayMeasured-v1", "SegwayMeasured-v0", "measured")]


@pytest.mark.parametrize("randomise", [False, True])
@pytest.mark.parametrize(("v1", "v0", "observe"), IDS)
def test_gymnasium_and_sb3_checkers_pass(v1: str, v0: str, observe: str, randomise: bool) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(v1, randomise=randomise)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_checker.check_env(env.unwrapped)
    assert env.observation_space.shape == gym.make(v0).observation_space.shape


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"actuation_delay": 4},
        {"force_limit": 175.0},
        {"pushes": RandomPushes(rate=0.5, force_range=(200.0, 400.0), duration=0.15)},
        {"mass_step": MassStep(0.5, 40.0)},
        {"sensor_noise_std": (0.01, 0.02, 0.004, 0.02)},
    ],
)
def test_v1_is_v0_seen_in_error_coordinates(kwargs: dict[str, Any]) -> None:
    """With the reference set by reset options (what the evaluator does) v1 = v1_features(v0), reward ×100."""
    e0 = gym.make("Segway-v0", rider_mass_range=None, **kwargs)
    e1 = gym.make("Segway-v1", rider_mass_range=None, **kwargs)
    opts = {"reference": StepReference(1.0), "rider_mass": 80.0}
    o0, i0 = e0.reset(seed=10_000, options=opts)
    o1, i1 = e1.reset(seed=10_000, options=opts)
    assert np.array_equal(v1_features(o0, "state"), o1)
    rng = np.random.default_rng(0)
    for _ in range(300):
        a = rng.uniform(-0.3, 0.3, size=1).astype(np.float32)
        o0, rew0, t0, _, i0 = e0.step(a)
        o1, rew1, t1, _, i1 = e1.step(a)
        r0, r1 = float(rew0), float(rew1)
        assert np.array_equal(v1_features(o0, "state"), o1)
        assert np.array_equal(i0["state"], i1["state"])
        assert t0 == t1
        if t0:
            assert r1 == pytest.approx(100.0 * (r0 + 100.0) - DEFAULT_FALL_PENALTY)
            break
        assert r1 == pytest.approx(100.0 * r0, rel=1e-12)


def test_measured_features_and_bounds() -> None:
    env = gym.make("SegwayMeasured-v1", reference=SineReference(0.25, 1.0))
    obs, _ = env.reset(seed=3)
    assert obs.shape == (4,)
    assert env.observation_space.contains(obs)
    raw = np.array([[0.7, 0.01, 0.5, 0.2]], dtype=np.float32)
    assert v1_features(raw, "measured").tolist() == [
        [np.float32(0.7) - np.float32(0.5), np.float32(0.01), np.float32(0.2), np.float32(0.7)]
    ]


def test_fall_pays_the_v1_penalty() -> None:
    env = gym.make("Segway-v1", fall_penalty=50.0, reward_scale=1.0, reference=StepReference(0.0))
    env.reset(seed=0, options={"initial_state": [0.0, 0.0, 0.5, 2.0]})
    for _ in range(200):
        _, rew, terminated, _, info = env.step(np.array([0.0], dtype=np.float32))
        if terminated:
            break
    reward = float(rew)
    assert terminated
    assert reward < -50.0
    assert reward == pytest.approx(-0.01 * sum(info["cost"].values()) - 50.0)


def test_training_references_are_drawn_per_episode_and_seeded() -> None:
    env = gym.make("Segway-v1")
    refs = []
    for seed in range(40):
        env.reset(seed=seed)
        refs.append(env.unwrapped._reference)  # type: ignore[attr-defined]
    kinds = {type(r).__name__ for r in refs}
    assert {"StepReference", "SineReference", "SquareReference"} <= kinds
    steps = [r for r in refs if isinstance(r, StepReference) and r.amplitude != 0.0]
    assert all(0.2 <= abs(r.amplitude) <= 1.5 and 0.0 <= r.time <= 4.0 for r in steps)
    assert all(0.3 <= r.omega <= 1.5 for r in refs if isinstance(r, SineReference))
    env.reset(seed=7)
    first = env.unwrapped._reference  # type: ignore[attr-defined]
    env.reset(seed=7)
    assert env.unwrapped._reference == first  # type: ignore[attr-defined]


def test_position_offset_shifts_the_unshifted_draw_and_decouples_x_from_the_error() -> None:
    plain, shifted = TrainingReferences(), TrainingReferences(position_offset=(0.5, 1.5))
    offsets = []
    for seed in range(30):
        base, initial = plain.draw(np.random.default_rng(seed))
        ref, initial_shifted = shifted.draw(np.random.default_rng(seed))
        assert isinstance(ref, ShiftedReference) and ref.base == base and initial_shifted == initial
        offsets.append(ref.offset)
    assert all(0.5 <= abs(o) <= 1.5 for o in offsets) and min(offsets) < 0 < max(offsets)
    env = gym.make("Segway-v1", training_references=shifted)
    obs, info = env.reset(seed=4)
    offset = env.unwrapped._reference.offset  # type: ignore[attr-defined]
    r0 = info["reference"]
    assert abs(r0 - offset) <= 1.5  # the base reference at t = 0 is within its amplitude
    np.testing.assert_allclose(obs[0], obs[5] - r0, atol=1e-6)  # x − r against x
    assert abs(obs[5]) <= 0.05 + 1e-6  # the cart starts near 0, the reference does not


def test_options_reference_wins_over_the_training_distribution() -> None:
    env = gym.make("Segway-v1")
    _, info = env.reset(seed=1, options={"reference": StepReference(1.0)})
    assert info["reference"] == 1.0


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"reward_scale": 0.0}, ValueError, "reward_scale"),
        ({"fall_penalty": -1.0}, ValueError, "fall_penalty"),
        ({"training_references": "step"}, TypeError, "training_references"),
        ({"reference": "step", "training_references": TrainingReferences()}, ValueError, "not both"),
        ({"randomise": "yes"}, TypeError, "randomise"),
        ({"randomise": True, "actuation_delay": 2}, ValueError, "actuation_delay"),
    ],
)
def test_bad_v1_arguments_are_named(kwargs: dict[str, Any], error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        gym.make("Segway-v1", **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"weights": (1.0, 0.0, 0.0)}, "weights"),
        ({"weights": (0.0, 0.0, 0.0, 0.0)}, "weights"),
        ({"step_amplitude": (1.5, 0.2)}, "step_amplitude"),
        ({"sine_omega": (0.0, 1.0)}, "sine_omega"),
        ({"tilt_probability": 1.5}, "tilt_probability"),
        ({"position_offset": (-1.0, 1.0)}, "position_offset"),
    ],
)
def test_bad_training_references_are_named(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        TrainingReferences(**kwargs)  # type: ignore[arg-type]


def test_v0_is_registered_unchanged_and_not_flagged_out_of_date() -> None:
    spec = gym.spec("Segway-v0")
    assert spec.entry_point == "segway_env.env:SegwayEnv"
    assert segway_env.MAX_EPISODE_STEPS == gym.spec("Segway-v1").max_episode_steps
    # In a fresh interpreter (pytest resets warning filters per test): no "Segway-v0 is out of date".
    code = "import gymnasium as gym, segway_env; gym.make('Segway-v0'); gym.make('SegwayMeasured-v0')"
    done = subprocess.run([sys.executable, "-W", "default", "-c", code], capture_output=True, text=True, check=True)
    assert "out of date" not in done.stderr


def test_j_consistent_fall_cost_makes_the_return_minus_100_j() -> None:
    """fall_cost_rate=10 (eval.metrics.FALL_COST_RATE), fall_penalty=0: return = −100 · J, fall or not."""
    from eval.metrics import FALL_COST_RATE

    env = gym.make("Segway-v1", fall_cost_rate=FALL_COST_RATE, fall_penalty=0.0, reference=StepReference(1.0))
    env.reset(seed=0, options={"initial_state": [0.0, 0.0, 0.3, 1.0]})
    total, cost_j, steps = 0.0, 0.0, 0
    for _ in range(1000):
        _, rew, terminated, _, info = env.step(np.array([0.0], dtype=np.float32))
        total += float(rew)
        cost_j += 0.01 * sum(info["cost"].values())
        steps += 1
        if terminated:
            break
    assert terminated and steps < 1000
    j = cost_j + (1000 - steps) * 0.01 * FALL_COST_RATE
    assert total == pytest.approx(-100.0 * j, rel=1e-9)
    with pytest.raises(ValueError, match="fall_cost_rate"):
        gym.make("Segway-v1", fall_cost_rate=-1.0)
