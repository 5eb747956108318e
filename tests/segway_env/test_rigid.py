"""SegwayRigid-v0 and SegwayWheeled-v0: the API and determinism tests of Segway-v0, terrain, errors."""

from __future__ import annotations

import pickle
import sys
import warnings
from typing import Any

import control as ct
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import segway_env
from segway_env import MassStep, Push, RandomPushes, SegwayParams
from segway_env.dynamics import linearize
from segway_env.rigid import RigidSegway, SegwayRigidEnv
from segway_env.terrain import TERRAIN_NAMES, Terrain, make_terrain
from segway_env.wheeled import SegwayWheeledEnv, WheeledSegway, WheelParams

pytest.importorskip("pymunk")

#: (id, extra make kwargs) of every pymunk env variant under test.
VARIANTS = [
    ("SegwayRigid-v0", {}),
    ("SegwayRigid-v0", {"observe": "measured"}),
    ("SegwayWheeled-v0", {}),
    ("SegwayWheeled-v0", {"terrain": "rough"}),
]
NAMES = ["rigid", "rigid-measured", "wheeled-flat", "wheeled-rough"]


def _make(env_id: str, kwargs: dict[str, Any]) -> gym.Env:  # type: ignore[type-arg]
    return gym.make(env_id, **kwargs)


def _lqr_gain() -> np.ndarray:
    """Normalised-action gain of a continuous LQR on the env's own weights (a test controller)."""
    weights = segway_env.CostWeights()
    A, B = linearize()
    K, _, _ = ct.lqr(A, B, weights.state_matrix, weights.input_matrix(500.0))
    return -np.asarray(K)[0] / 500.0


def _lqr_episode(env: gym.Env, seed: int, options: dict[str, Any]) -> tuple[int, bool, dict[str, Any]]:  # type: ignore[type-arg]
    gain = _lqr_gain()
    obs, info = env.reset(seed=seed, options=options)
    steps = 0
    while True:
        err = np.array([obs[0] - obs[4], obs[1] - obs[5], obs[2], obs[3]])
        obs, _, terminated, truncated, info = env.step(np.array([np.clip(gain @ err, -1, 1)], dtype=np.float32))
        steps += 1
        if terminated or truncated:
            return steps, bool(truncated), info


# ---------------------------------------------------------------------- the API tests of Segway-v0
@pytest.mark.parametrize(("env_id", "kwargs"), VARIANTS, ids=NAMES)
def test_gymnasium_check_env_without_warnings(env_id: str, kwargs: dict[str, Any]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(_make(env_id, kwargs).unwrapped)


@pytest.mark.parametrize(("env_id", "kwargs"), VARIANTS[::2], ids=NAMES[::2])
def test_sb3_check_env_without_warnings(env_id: str, kwargs: dict[str, Any]) -> None:
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(_make(env_id, kwargs), warn=True)


def test_registration() -> None:
    for env_id, cls in (("SegwayRigid-v0", SegwayRigidEnv), ("SegwayWheeled-v0", SegwayWheeledEnv)):
        assert gym.spec(env_id).max_episode_steps == segway_env.MAX_EPISODE_STEPS
        env = gym.make(f"segway_env:{env_id}")
        assert type(env.unwrapped) is cls
        assert env.observation_space == gym.make("Segway-v0").observation_space
        assert env.action_space == gym.make("Segway-v0").action_space
    for twins in (segway_env.RIGID_IDS, segway_env.WHEELED_IDS):
        for lagrangian_id, twin_id in twins.items():
            assert gym.make(twin_id).observation_space == gym.make(lagrangian_id).observation_space
            assert gym.spec(twin_id).max_episode_steps == gym.spec(lagrangian_id).max_episode_steps


@pytest.mark.parametrize(("env_id", "kwargs"), VARIANTS, ids=NAMES)
def test_seeded_rollouts_are_bit_identical(env_id: str, kwargs: dict[str, Any], seeded_rollout: Any) -> None:
    obs_a, rew_a = seeded_rollout(_make(env_id, kwargs), seed=11, steps=150)
    obs_b, rew_b = seeded_rollout(_make(env_id, kwargs), seed=11, steps=150)
    obs_c, _ = seeded_rollout(_make(env_id, kwargs), seed=12, steps=150)
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rew_a, rew_b)
    assert not np.array_equal(obs_a, obs_c)


@pytest.mark.parametrize(("env_id", "kwargs"), VARIANTS[::2], ids=NAMES[::2])
def test_observation_always_inside_space_even_after_falls(
    env_id: str, kwargs: dict[str, Any], falls_with_observations_in_space: Any
) -> None:
    env = _make(env_id, kwargs)
    assert falls_with_observations_in_space(env, 400) > 3


@pytest.mark.parametrize("env_id", ["SegwayRigid-v0", "SegwayWheeled-v0"])
def test_episode_draws_are_those_of_segway_v0(env_id: str) -> None:
    """Same seed, same rider mass, reference, initial state and random pushes as the Lagrangian env."""
    pushes = RandomPushes(rate=2.0)
    lag = gym.make("Segway-v0", pushes=pushes)
    other = gym.make(env_id, pushes=pushes)
    for seed in (0, 5):
        obs_l, info_l = lag.reset(seed=seed)
        obs_o, info_o = other.reset(seed=seed)
        np.testing.assert_array_equal(obs_l, obs_o)
        assert info_l["rider_mass"] == info_o["rider_mass"]
        zero = np.zeros(1, dtype=np.float32)
        pushes_l = [lag.step(zero)[4]["push"] for _ in range(40)]
        pushes_o = [other.step(zero)[4]["push"] for _ in range(40)]
        assert pushes_l == pushes_o
        # the rest of the seeded schedules (the riders may fall early): the same, and not empty
        later_l = [lag.unwrapped._push_schedule.force(0.01 * k) for k in range(40, 1000)]  # type: ignore[attr-defined]
        later_o = [other.unwrapped._push_schedule.force(0.01 * k) for k in range(40, 1000)]  # type: ignore[attr-defined]
        assert later_l == later_o and any(p != 0.0 for p in later_l)


def test_lqr_balances_for_the_whole_time_limit_on_rigid_body_physics() -> None:
    steps, truncated, info = _lqr_episode(gym.make("SegwayRigid-v0"), 0, {"reference": "step", "rider_mass": 100.0})
    assert truncated and steps == 1000
    assert info["state"][0] == pytest.approx(1.0, abs=0.02)  # type: ignore[index]


def test_info_has_the_keys_and_units_of_segway_v0() -> None:
    zero = np.zeros(1, dtype=np.float32)
    info_l = gym.make("Segway-v0").reset(seed=3)[1]
    env = gym.make("SegwayRigid-v0")
    info_r = env.reset(seed=3)[1]
    assert info_l.keys() == info_r.keys()
    step_l = gym.make("Segway-v0")
    step_l.reset(seed=3)
    a, b = step_l.step(zero)[4], env.step(zero)[4]
    assert a.keys() == b.keys() and a["cost"].keys() == b["cost"].keys()
    assert b["state"].shape == (4,) and b["state"].dtype == np.float64


def test_pickling_keeps_the_episode() -> None:
    """pymunk does not pickle its warm-start impulses; the worlds pickle by replay, exactly."""
    for env_id in ("SegwayRigid-v0", "SegwayWheeled-v0"):
        env = gym.make(env_id, mass_step=MassStep(time=0.02, delta=15.0))
        env.reset(seed=5)
        for _ in range(5):
            env.step(np.array([0.1], dtype=np.float32))
        clone = pickle.loads(pickle.dumps(env))
        assert clone.unwrapped.world.rider_mass == env.unwrapped.world.rider_mass  # type: ignore[attr-defined]
        for _ in range(20):
            a = env.step(np.array([0.2], dtype=np.float32))
            b = clone.step(np.array([0.2], dtype=np.float32))
            np.testing.assert_array_equal(a[0], b[0])
            assert a[1] == b[1]


# ---------------------------------------------------------------------- disturbances reach the bodies
def test_mass_step_changes_the_rider_body_mid_episode() -> None:
    env = gym.make("SegwayRigid-v0", mass_step=MassStep(time=0.05, delta=30.0), rider_mass_range=None)
    env.reset(seed=0)
    masses = [env.step(np.zeros(1, dtype=np.float32))[4]["rider_mass"] for _ in range(10)]
    assert masses[0] == 100.0 and masses[-1] == 130.0
    assert env.unwrapped.world.rider_mass == 130.0  # type: ignore[attr-defined]


def test_push_tips_the_rider_the_way_it_pushes() -> None:
    tilts = {}
    for force in (-200.0, 200.0):
        env = gym.make("SegwayRigid-v0", pushes=[Push(time=0.0, force=force, duration=0.1)])
        env.reset(seed=0, options={"initial_state": [0.0, 0.0, 0.0, 0.0]})
        for _ in range(10):
            info = env.step(np.zeros(1, dtype=np.float32))[4]
        assert info["push"] == 0.0 or info["time"] < 0.1 + 1e-9
        tilts[force] = info["state"][2]
    assert tilts[200.0] > 0.005 and tilts[-200.0] < -0.005


def test_actuator_force_limit_applies_to_the_pymunk_cart() -> None:
    env = gym.make("SegwayRigid-v0", force_limit=120.0)
    env.reset(seed=0)
    assert env.step(np.ones(1, dtype=np.float32))[4]["force"] == 120.0


# ---------------------------------------------------------------------- rendering
def _orange(frame: np.ndarray) -> np.ndarray:
    return (frame[..., 0] > 180) & (frame[..., 1] > 90) & (frame[..., 1] < 150) & (frame[..., 2] < 90)


def test_rgb_array_frame_of_the_rigid_backend() -> None:
    pytest.importorskip("pygame")
    env = gym.make("SegwayRigid-v0", render_mode="rgb_array")
    env.reset(seed=0, options={"initial_state": [1.0, 0.0, 0.3, 0.0]})
    frame = env.render()
    assert frame.shape == (400, 800, 3) and frame.dtype == np.uint8
    cols = np.nonzero(_orange(frame))[1]
    assert cols.size > 500 and np.median(cols) > 400 + 1.0 * 800 / 11
    env.close()


def test_rgb_array_frame_shows_the_terrain_under_the_wheel() -> None:
    pytest.importorskip("pygame")
    env = gym.make("SegwayWheeled-v0", render_mode="rgb_array", terrain=Terrain(grade=0.1))
    env.reset(seed=0, options={"initial_state": [-2.0, 0.0, -0.2, 0.0]})
    frame = env.render()
    assert frame.shape == (400, 800, 3)
    ground = (np.abs(frame[..., 0].astype(int) - 150) < 3) & (np.abs(frame[..., 1].astype(int) - 125) < 3)
    rows = np.nonzero(ground)
    # a 10 % climb: the ground's top edge is higher (smaller row) on the right than on the left
    left = rows[0][rows[1] < 100].min()
    right = rows[0][rows[1] > 700].min()
    assert left - right > 0.1 * 600 * 0.8 * (800 / 11) / 100
    # the rider leans back (towards −x): orange pixels left of the wheel's column
    cols = np.nonzero(_orange(frame))[1]
    assert cols.size > 500 and np.median(cols) < 400 - 2.0 * 800 / 11
    env.close()


# ---------------------------------------------------------------------- the wheeled world
def test_wheeled_torque_drives_forward_and_tilts_the_rider_back() -> None:
    ground = Terrain().profile(np.random.default_rng(0))
    world = WheeledSegway(SegwayParams(), WheelParams(), ground, [0.0, 0.0, 0.0, 0.0])
    for _ in range(10):
        world.advance(force=100.0, push=0.0, dt=0.01, substeps=20)
    x, x_dot, theta, _ = world.state
    assert x_dot > 0.1 and x > 0.0 and theta < -0.01
    assert abs(world.clearance) < 1e-4 and abs(world.slip_speed) < 1e-3  # rolls, does not skid


def test_a_hard_launch_unloads_the_wheel_and_it_skids() -> None:
    """500 N from rest swings the rider back so fast that the ground, which can only push, lets go.

    The groove of the cart model holds the cart down in both directions; this world's contact
    cannot, so a force the Lagrangian model takes in its stride makes the wheel skid.
    """
    ground = Terrain().profile(np.random.default_rng(0))
    world = WheeledSegway(SegwayParams(), WheelParams(), ground, [0.0, 0.0, 0.0, 0.0])
    slips = []
    for _ in range(10):
        world.advance(force=500.0, push=0.0, dt=0.01, substeps=20)
        slips.append(abs(world.slip_speed))
    assert slips[0] < 1e-3 < 1.0 < slips[-1]


def test_wheeled_lqr_holds_the_grade_with_the_predicted_offset() -> None:
    """On a 5 % climb the static LQR needs F = (M + m) g sin α: a steady offset F / |K_x| ahead of r."""
    env = gym.make("SegwayWheeled-v0", terrain="slope", rider_mass_range=None)
    steps, truncated, info = _lqr_episode(env, 0, {"reference": "step"})
    assert truncated and steps == 1000
    p = SegwayParams()
    slope_force = p.total_mass * p.g * np.sin(np.arctan(make_terrain("slope").grade))
    offset = slope_force / abs(_lqr_gain()[0] * 500.0)
    assert info["state"][0] - 1.0 == pytest.approx(offset, rel=0.05)  # type: ignore[index]


def test_hard_torque_on_low_friction_makes_the_wheel_spin() -> None:
    ground = Terrain().profile(np.random.default_rng(0))
    slips = {}
    for friction in (0.9, 0.05):
        world = WheeledSegway(SegwayParams(), WheelParams(friction=friction), ground, [0.0, 0.0, 0.0, 0.0])
        for _ in range(5):
            world.advance(force=150.0, push=0.0, dt=0.01, substeps=20)
        slips[friction] = abs(world.slip_speed)
    # traction needs about 130 N: within 0.9 of the 1078 N load, far beyond 0.05 of it
    assert slips[0.9] < 1e-3 < 0.1 < slips[0.05]


def test_rough_terrain_is_seeded_and_changes_per_episode() -> None:
    env = gym.make("SegwayWheeled-v0", terrain="rough")
    env.reset(seed=4)
    first = env.unwrapped.wheeled_world.ground_y.copy()  # type: ignore[attr-defined]
    env.reset()
    second = env.unwrapped.wheeled_world.ground_y.copy()  # type: ignore[attr-defined]
    env.reset(seed=4)
    again = env.unwrapped.wheeled_world.ground_y  # type: ignore[attr-defined]
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, second)


# ---------------------------------------------------------------------- terrain profiles
def test_terrain_profile_features() -> None:
    rng = np.random.default_rng(0)
    xs, ys = Terrain(grade=-0.04).profile(rng)
    np.testing.assert_allclose(np.diff(ys) / np.diff(xs), -0.04)
    xs, ys = Terrain(bump_height=0.05, bump_spacing=1.5, bump_width=0.4).profile(rng)
    assert ys.max() == pytest.approx(0.05, abs=1e-9) and ys.min() == 0.0
    assert ys[np.argmin(np.abs(xs - 0.75))] == pytest.approx(0.05)  # first bump centred at spacing / 2
    xs, ys = Terrain(roughness=0.02, extent=50.0).profile(np.random.default_rng(1))
    assert np.std(ys) == pytest.approx(0.02, rel=0.25)
    assert float(np.interp(0.0, xs, ys)) == pytest.approx(0.0, abs=1e-12)
    assert set(TERRAIN_NAMES) == {"flat", "slope", "bumps", "rough"}


def test_flat_terrain_does_not_touch_the_generator() -> None:
    rng = np.random.default_rng(0)
    Terrain(grade=0.05, bump_height=0.02).profile(rng)
    assert rng.random() == np.random.default_rng(0).random()


# ---------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"grade": 0.5}, r"Terrain.grade must be finite with \|grade\| <= 0.3"),
        ({"bump_height": -0.1}, "Terrain.bump_height must be a finite number >= 0 m, got -0.1"),
        ({"roughness": float("nan")}, "Terrain.roughness must be a finite number >= 0"),
        ({"resolution": 0.0}, "Terrain.resolution must be a finite number > 0 m"),
        ({"resolution": 9.0}, "must not exceed extent"),
    ],
)
def test_bad_terrain(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Terrain(**kwargs)


def test_bad_terrain_name_and_type() -> None:
    with pytest.raises(ValueError, match=r"terrain must be one of \('flat', 'slope', 'bumps', 'rough'\)"):
        gym.make("SegwayWheeled-v0", terrain="mud")
    with pytest.raises(TypeError, match="terrain must be a name"):
        make_terrain(3)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("env_id", "kwargs", "error", "match"),
    [
        ("SegwayRigid-v0", {"solver_iterations": 0}, ValueError, "solver_iterations must be an integer >= 1, got 0"),
        ("SegwayRigid-v0", {"substeps": 0}, ValueError, "substeps must be an integer >= 1"),
        ("SegwayRigid-v0", {"max_forse": 3.0}, TypeError, "max_forse"),
        ("SegwayWheeled-v0", {"wheel": WheelParams(mass=12.0)}, ValueError, "wheel.mass=12.0 kg must be below"),
        ("SegwayWheeled-v0", {"wheel": (0.2, 1.0)}, TypeError, "wheel must be a WheelParams"),
        ("SegwayWheeled-v0", {"terrain": Terrain(extent=4.0)}, ValueError, "terrain.extent=4.0 m must exceed"),
    ],
)
def test_bad_constructor_arguments(env_id: str, kwargs: dict[str, Any], error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        gym.make(env_id, **kwargs)


def test_bad_world_arguments() -> None:
    with pytest.raises(ValueError, match=r"state must be 4 finite floats"):
        RigidSegway(SegwayParams(), [0.0, 0.0, float("nan"), 0.0])
    with pytest.raises(TypeError, match="params must be a SegwayParams"):
        RigidSegway({"m": 1.0}, [0.0] * 4)  # type: ignore[arg-type]
    world = RigidSegway(SegwayParams(), [0.0] * 4)
    with pytest.raises(ValueError, match="dt must be a finite number > 0 s"):
        world.advance(force=0.0, push=0.0, dt=-0.01, substeps=1)
    with pytest.raises(ValueError, match="force and push must be finite"):
        world.advance(force=float("inf"), push=0.0, dt=0.01, substeps=1)
    with pytest.raises(ValueError, match="rider_mass must be a finite number > 0 kg"):
        world.rider_mass = 0.0
    with pytest.raises(ValueError, match=r"WheelParams\.radius must be a finite number > 0"):
        WheelParams(radius=0.0)
    with pytest.raises(ValueError, match="ground must be two 1-D arrays"):
        WheeledSegway(SegwayParams(), WheelParams(), (np.zeros(3), np.zeros(4)), [0.0] * 4)


def test_step_before_reset_is_an_error() -> None:
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        SegwayRigidEnv().step(np.zeros(1, dtype=np.float32))


def test_missing_pymunk_gives_the_install_command(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pymunk", None)
    with pytest.raises(ImportError, match=r'pip install "segway-gym\[pymunk\]"'):
        gym.make("SegwayRigid-v0")


def test_frame_strip_command_writes_the_frames(tmp_path: Any, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("pygame")
    import matplotlib.image

    from segway_env.terrain_frames import main

    out = tmp_path / "strip.png"
    main(["--out", str(out), "--frames", "2", "--every", "0.2", "--terrain", "bumps"])
    assert "2 frames at t = 0.0, 0.2 s" in capsys.readouterr().out
    image = matplotlib.image.imread(out)
    assert image.ndim == 3 and image.shape[1] > image.shape[0] > 100
    assert not list(tmp_path.glob("tmp*"))  # written atomically, no temporary left behind
