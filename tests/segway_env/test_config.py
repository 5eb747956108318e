"""EnvConfig: one validated home for every env keyword, and careless inputs refused where they enter."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import segway_env  # noqa: F401 - registers the ids
from segway_env import SegwayEnv, StepReference
from segway_env.config import MAX_POLE_DT, EnvConfig
from segway_env.vector import SegwayVectorEnv


def test_envs_and_gym_make_take_the_same_config() -> None:
    cfg = EnvConfig(max_force=300.0, reference="step")
    single, vec = SegwayEnv(config=cfg), SegwayVectorEnv(2, config=cfg)
    assert single.config == vec.config == cfg and single.max_force == 300.0
    made = gym.make("Segway-v0", max_force=300.0, reference="step")
    assert made.unwrapped.config == EnvConfig(max_force=300.0, reference="step", dt=0.01)  # type: ignore[attr-defined]
    # keywords replace fields of a given config
    assert SegwayEnv(config=cfg, max_force=200.0).config == EnvConfig(max_force=200.0, reference="step")


@pytest.mark.parametrize(
    "make", [SegwayEnv, lambda **kw: SegwayVectorEnv(2, **kw), lambda **kw: gym.make("Segway-v0", **kw)]
)
def test_unknown_keyword_names_the_closest_one(make: Any) -> None:
    with pytest.raises(
        TypeError, match=r"unexpected keyword argument\(s\) \['rider_mas_range'\]; did you mean 'rider_mass_range'"
    ):
        make(rider_mas_range=(60.0, 140.0))


@pytest.mark.parametrize("value", [np.float32(80.0), np.int64(80), np.array(80.0), 80, 80.0])
def test_rider_mass_option_takes_numpy_scalars(value: Any) -> None:
    env = gym.make("Segway-v0")
    _, info = env.reset(seed=0, options={"rider_mass": value})
    assert info["rider_mass"] == 80.0 and type(info["rider_mass"]) is float


@pytest.mark.parametrize("value", [True, np.bool_(True), "80", [80.0]])
def test_rider_mass_option_refuses_booleans_and_non_numbers(value: Any) -> None:
    env = gym.make("Segway-v0")
    with pytest.raises(TypeError, match=r"options\['rider_mass'\] must be a real number in kg \(e\.g\. 80\.0\), got"):
        env.reset(seed=0, options={"rider_mass": value})
    with pytest.raises(ValueError, match=r"options\[.rider_mass.\] must be a finite number > 0, got -5\.0 kg"):
        env.reset(seed=0, options={"rider_mass": -5})


@pytest.mark.parametrize("value", ["80", 80.0, ("60", 140.0), (60.0,), {"low": 60.0}])
def test_rider_mass_range_of_the_wrong_type_is_refused_at_construction(value: Any) -> None:
    with pytest.raises(
        TypeError, match=r"rider_mass_range must be a MassRange, a \(low, high\) pair|rider_mass_range must be a real"
    ):
        gym.make("Segway-v0", rider_mass_range=value)


def test_rider_mass_range_pairs_of_numpy_numbers_are_accepted() -> None:
    env = gym.make("Segway-v0", rider_mass_range=(np.float32(70.0), np.int64(90)))
    _, info = env.reset(seed=1)
    assert 70.0 <= info["rider_mass"] <= 90.0


def test_dt_too_long_for_the_unstable_pole_is_refused() -> None:
    pole = EnvConfig().unstable_pole
    assert pole == pytest.approx(7.599, abs=1e-3)
    with pytest.raises(
        ValueError, match=r"dt=1\.0 s is too long for this plant: its unstable pole p = 7\.6 rad/s.*dt <= 0\.0526 s"
    ):
        gym.make("Segway-v0", dt=1.0)
    limit = MAX_POLE_DT / pole
    EnvConfig(dt=0.99 * limit, rider_mass_range=None)  # just inside for the 100 kg rider: accepted
    with pytest.raises(ValueError, match=r"rider_mass_range high=140\.0 kg is outside the rider masses"):
        EnvConfig(dt=0.99 * limit)  # but a 140 kg rider's faster pole is not resolved at that dt
    with pytest.raises(ValueError, match="too long"):
        EnvConfig(dt=1.01 * limit)
    with pytest.raises(TypeError, match="dt must be a real number"):
        EnvConfig(dt=True)  # type: ignore[arg-type]
    assert math.isclose(EnvConfig(dt=np.float32(0.02)).dt, 0.02, rel_tol=1e-6)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"substeps": 0}, ValueError, "substeps must be an integer >= 1"),
        ({"substeps": True}, ValueError, "substeps must be an integer >= 1"),
        ({"actuation_delay": 1.5}, ValueError, "actuation_delay must be an integer >= 0"),
        ({"max_force": "500"}, TypeError, "max_force must be a real number"),
        ({"sensor_noise_std": "0.1"}, TypeError, "sensor_noise_std must be a number"),
        ({"pushes": "often"}, TypeError, "pushes must be a RandomPushes or a sequence of Push"),
        ({"reference": "stpe"}, ValueError, "did you mean 'step'"),
        ({"weights": {"position": 1.0}}, TypeError, "weights must be a CostWeights"),
        ({"fall_penalty": -1.0}, ValueError, "fall_penalty must be finite and >= 0"),
    ],
)
def test_every_keyword_is_validated_where_it_enters(kwargs: dict[str, Any], error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        gym.make("Segway-v0", **kwargs)


def test_a_reference_returning_nan_is_refused_before_any_observation() -> None:
    def broken(t: Any) -> tuple[Any, Any]:
        t = np.asarray(t, dtype=np.float64)
        return np.where(t >= 5.0, np.nan, 0.5), np.zeros_like(t)

    env = gym.make("Segway-v0", reference=broken)
    with pytest.raises(ValueError, match=r"returned a non-finite value at t=5.01 s: r=nan, r_dot=0.0"):
        env.reset(seed=0)
    vec = SegwayVectorEnv(2, reference=broken)
    with pytest.raises(ValueError, match="non-finite value"):
        vec.reset(seed=0)


def test_a_reference_beyond_the_observation_bound_warns() -> None:
    env = gym.make("Segway-v0")
    with pytest.warns(UserWarning, match=r"reaches \|r\| = 20 m.*beyond the observation bounds 10 m"):
        obs, _ = env.reset(seed=0, options={"reference": StepReference(20.0)})
    assert obs[4] == 10.0  # clipped, but no longer silently


def test_stepping_after_termination_warns_and_charges_nothing() -> None:
    env = gym.make("Segway-v0", reference="step").unwrapped  # no passive checker, to see our own warning
    env.reset(seed=0)
    for _ in range(300):
        obs, reward, terminated, _, _ = env.step(np.array([1.0], dtype=np.float32))
        if terminated:
            break
    assert terminated and reward < -100.0
    with pytest.warns(UserWarning, match="already returned terminated = True"):
        again, reward2, terminated2, truncated2, info = env.step(np.array([1.0], dtype=np.float32))
    assert np.array_equal(again, obs) and reward2 == 0.0 and terminated2 and not truncated2
    assert info["stepped_after_termination"]


@pytest.mark.parametrize("env_id", ["Segway-v0", "SegwayMeasured-v0"])
def test_make_vec_with_rgb_array_renders_every_row(env_id: str) -> None:
    pytest.importorskip("pygame")
    envs = gym.make_vec(env_id, 3, vectorization_mode="vector_entry_point", render_mode="rgb_array")
    assert envs.render_mode == "rgb_array"
    envs.reset(seed=0)
    envs.step(np.zeros((3, 1), dtype=np.float32))
    frames = envs.render()
    assert isinstance(frames, tuple) and len(frames) == 3
    assert all(f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3 for f in frames)
    assert not np.array_equal(frames[0], frames[1])  # each row's own state
    envs.close()


def test_the_pymunk_backends_take_the_config_too() -> None:
    pytest.importorskip("pymunk")
    from segway_env.rigid import RIGID_SUBSTEPS, SegwayRigidEnv
    from segway_env.wheeled import WHEELED_SUBSTEPS, SegwayWheeledEnv

    cfg = EnvConfig(max_force=300.0, reference="step")
    for cls, substeps in ((SegwayRigidEnv, RIGID_SUBSTEPS), (SegwayWheeledEnv, WHEELED_SUBSTEPS)):
        env = cls(config=cfg)
        assert env.max_force == 300.0 and env.substeps == substeps  # the backend's own sub-step default
        with pytest.raises(TypeError, match="did you mean 'max_force'"):
            cls(max_forc=1.0)
