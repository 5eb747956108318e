"""SegwayVectorEnv: one row is the single env bit for bit, every row replays in a single env, autoreset, API, errors."""

from __future__ import annotations

from typing import Any

import control
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.vector.utils import batch_space

import segway_env
from segway_env import MassStep, Push, RandomPushes, SegwayEnv
from segway_env.dynamics import linearize
from segway_env.vector import SegwayVectorEnv

CONFIGS: dict[str, dict[str, Any]] = {
    "state": {"id": "Segway-v0"},
    "measured": {"id": "SegwayMeasured-v0"},
    "noise-delay-limit": {"id": "Segway-v0", "sensor_noise_std": 0.01, "actuation_delay": 3, "force_limit": 200.0},
    "mass-step-sine": {"id": "Segway-v0", "mass_step": MassStep(0.1, 30.0), "reference": "sine", "substeps": 2},
    "fixed-pushes": {"id": "Segway-v0", "pushes": [Push(0.05, 80.0), Push(0.1, -50.0, 0.2)], "reference": "square"},
    "random-pushes-noise": {"id": "SegwayMeasured-v0", "pushes": RandomPushes(rate=5.0)},
    "random-pushes": {"id": "Segway-v0", "pushes": RandomPushes(rate=5.0), "rider_mass_range": None},
}


def _pair(
    cfg: dict[str, Any], n: int, mode: AutoresetMode, max_episode_steps: int
) -> tuple[gym.vector.VectorEnv, gym.vector.VectorEnv]:  # type: ignore[type-arg]
    kwargs = {k: v for k, v in cfg.items() if k != "id"}
    sync = gym.make_vec(
        cfg["id"],
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        max_episode_steps=max_episode_steps,
        **kwargs,
    )
    vec = gym.make_vec(cfg["id"], num_envs=n, autoreset_mode=mode, max_episode_steps=max_episode_steps, **kwargs)
    assert isinstance(sync.unwrapped, SyncVectorEnv) and isinstance(vec.unwrapped, SegwayVectorEnv)
    return sync, vec


def _same(a: Any, b: Any, what: str, step: int) -> None:
    assert data_equivalence(a, b, exact=True), f"{what} differs at step {step}"


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=["next", "same"])
@pytest.mark.parametrize("name", list(CONFIGS))
def test_one_row_is_the_single_env_bit_for_bit(name: str, mode: AutoresetMode) -> None:
    """num_envs=1 seeded s == gym.make(id) seeded s: every observation, reward, flag and info, exactly."""
    seed = 3 + len(name)
    sync, vec = _pair(CONFIGS[name], 1, mode, max_episode_steps=45)
    _same(sync.reset(seed=seed), vec.reset(seed=seed), "reset", 0)
    rng = np.random.default_rng(seed)
    finished = 0
    for t in range(1, 241):
        if t == 70:  # an explicit reset mid-episode continues the generator (no seed)
            _same(sync.reset(), vec.reset(), "reset()", t)
            continue
        if t == 110:  # a reset with options
            opts = {"reset_mask": np.array([True]), "rider_mass": 75.0}
            _same(sync.reset(options=dict(opts)), vec.reset(options=dict(opts)), "reset_mask", t)
            continue
        actions = rng.uniform(-0.4, 0.4, size=(1, 1)).astype(np.float32)
        out_sync, out_vec = sync.step(actions), vec.step(actions)
        for what, a, b in zip(("obs", "reward", "terminated", "truncated", "info"), out_sync, out_vec, strict=True):
            _same(a, b, what, t)
        finished += int(np.sum(out_sync[2] | out_sync[3]))
    assert finished >= 3  # falls and truncations (45 steps) both happened, so autoresets were compared


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=["next", "same"])
@pytest.mark.parametrize("name", list(CONFIGS))
def test_rows_seeded_one_by_one_are_the_single_envs(name: str, mode: AutoresetMode) -> None:
    """reset(seed=[s0, s1, ...]) (Gymnasium's per-env seeds): row i == gym.make(id) seeded s_i, exactly."""
    n, seed = 4, 3 + len(name)
    sync, vec = _pair(CONFIGS[name], n, mode, max_episode_steps=45)
    seeds = [seed + 10 * i for i in range(n)]
    _same(sync.reset(seed=seeds), vec.reset(seed=seeds), "reset", 0)
    rng = np.random.default_rng(seed)
    finished = 0
    for t in range(1, 161):
        if t == 70:  # an explicit reset mid-episode continues each row's own generator
            _same(sync.reset(), vec.reset(), "reset()", t)
            continue
        if t == 110:  # a partial reset with options
            opts = {"reset_mask": np.array([True, False, True, False]), "rider_mass": 75.0}
            _same(sync.reset(options=dict(opts)), vec.reset(options=dict(opts)), "reset_mask", t)
            continue
        actions = rng.uniform(-0.4, 0.4, size=(n, 1)).astype(np.float32)
        out_sync, out_vec = sync.step(actions), vec.step(actions)
        for what, a, b in zip(("obs", "reward", "terminated", "truncated", "info"), out_sync, out_vec, strict=True):
            _same(a, b, what, t)
        finished += int(np.sum(out_sync[2] | out_sync[3]))
    assert finished >= 8


#: Configurations whose rows replay exactly in a single env started from the row's episode:
#: no observation noise and no random pushes, which the two envs draw from different streams.
REPLAYABLE: dict[str, dict[str, Any]] = {
    "state": CONFIGS["state"],
    "measured-noiseless": {"id": "SegwayMeasured-v0", "sensor_noise_std": 0.0},
    "delay-limit": {"id": "Segway-v0", "actuation_delay": 3, "force_limit": 200.0},
    "mass-step-sine": CONFIGS["mass-step-sine"],
    "fixed-pushes": CONFIGS["fixed-pushes"],
}


@pytest.mark.parametrize("name", list(REPLAYABLE))
def test_every_row_replays_in_a_single_env(name: str) -> None:
    """Row i of an 8-row env == a single env reset on row i's start (state, mass, reference), fed row i's actions."""
    cfg = REPLAYABLE[name]
    kwargs = {k: v for k, v in cfg.items() if k != "id"}
    n = 8
    vec = gym.make_vec(cfg["id"], num_envs=n, **kwargs)
    obs_v, info_v = vec.reset(seed=11)
    starts = [
        {**vec.unwrapped.episode_start(i), "initial_state": info_v["state"][i]}  # type: ignore[attr-defined]
        for i in range(n)
    ]
    singles = [gym.make(cfg["id"], **kwargs) for _ in range(n)]
    alive = np.ones(n, dtype=np.bool_)
    for i, env in enumerate(singles):
        obs_s, info_s = env.reset(seed=0, options=starts[i])
        assert np.array_equal(obs_s, obs_v[i]) and info_s["rider_mass"] == info_v["rider_mass"][i]
    rng = np.random.default_rng(5)
    for t in range(1, 400):
        actions = rng.uniform(-0.5, 0.5, size=(n, 1)).astype(np.float32)
        obs_v, rew_v, term_v, trunc_v, info_v = vec.step(actions)
        for i in np.flatnonzero(alive):
            obs_s, rew_s, term_s, trunc_s, info_s = singles[i].step(actions[i])
            assert np.array_equal(obs_s, obs_v[i]) and rew_s == rew_v[i] and term_s == term_v[i], (i, t)
            assert trunc_s == trunc_v[i] and np.array_equal(info_s["state"], info_v["state"][i])
            assert info_s["cost"] == {k: info_v["cost"][k][i] for k in info_s["cost"]}
            if term_s or trunc_s:
                alive[i] = False
        if not alive.any():
            break
    assert not alive.any()  # every row's first episode was compared to its end


def test_a_run_is_reproducible_from_its_seed() -> None:
    """Same seed and actions, same run; another seed, another run; per-row seeds are another run again."""
    runs = []
    for seed in (4, 4, 5, list(range(4, 20))):
        envs = SegwayVectorEnv(16, sensor_noise_std=0.01, pushes=RandomPushes(rate=5.0))
        obs, _ = envs.reset(seed=seed)
        rng = np.random.default_rng(0)
        trace = [obs]
        for _ in range(120):
            trace.append(envs.step(rng.uniform(-1, 1, size=(16, 1)).astype(np.float32))[0])
        runs.append(np.stack(trace))
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2]) and not np.array_equal(runs[0], runs[3])


def test_serial_and_parallel_kernels_agree_exactly() -> None:
    """threads=1 (serial loop), threads=k (numba's threads) and "auto" give the same numbers, bit for bit."""
    import numba

    from segway_env.threads import PARALLEL_ROWS

    results = []
    for threads in (1, numba.config.NUMBA_NUM_THREADS, "auto"):
        envs = SegwayVectorEnv(PARALLEL_ROWS + 3, reference="step", threads=threads)
        envs.reset(seed=2)
        rng = np.random.default_rng(1)
        results.append([envs.step(rng.uniform(-1, 1, size=(envs.num_envs, 1)).astype(np.float32)) for _ in range(60)])
    for other in results[1:]:
        for a, b in zip(results[0], other, strict=True):
            assert data_equivalence(a, b, exact=True)


def _lqr_gain() -> np.ndarray:  # type: ignore[type-arg]
    """Normalised-action LQR gain on the tracking error (the env's own weights)."""
    A, B = linearize()
    gain, _, _ = control.lqr(A, B, np.diag([1.0, 0.1, 1.0, 0.1]), np.array([[4.0 / 500.0**2]]))
    k: np.ndarray = np.asarray(gain, dtype=np.float64)[0] / 500.0  # type: ignore[type-arg]
    return k


def test_long_episode_without_time_limit_matches_the_unwrapped_env() -> None:
    """Past the 1024-step grid (no TimeLimit) both envs extend their tables; an LQR keeps the rider up."""
    k = _lqr_gain()
    kwargs: dict[str, Any] = {"rider_mass_range": None, "reference": "sine"}
    single = SegwayEnv(**kwargs)
    vec = SegwayVectorEnv(1, max_episode_steps=None, **kwargs)
    obs_s, _ = single.reset(seed=4)
    obs_v, _ = vec.reset(seed=4)
    assert np.array_equal(obs_s, obs_v[0])
    for _ in range(1100):
        err = obs_v[:, :4].astype(np.float64)  # tracking error [x - r, ẋ - ṙ, θ, θ̇]
        err[:, :2] -= obs_v[:, 4:6]
        act = np.clip(-(err @ k), -1.0, 1.0)[:, None].astype(np.float32)
        obs_s, rew_s, term_s, _, info_s = single.step(act[0])
        obs_v, rew_v, term_v, trunc_v, info_v = vec.step(act)
        assert np.array_equal(obs_s, obs_v[0]) and rew_s == rew_v[0] and term_s == term_v[0]
    assert not term_v.any() and not trunc_v.any()
    assert info_s["time"] == info_v["time"][0] and info_v["time"][0] > 10.9


def test_next_step_autoreset_returns_the_reset_observation() -> None:
    """The step after a done returns the reset observation, reward 0, no flags, time 0."""
    envs = gym.make_vec("Segway-v0", num_envs=3)
    envs.reset(seed=0)
    push = np.ones((3, 1), dtype=np.float32)
    for _ in range(200):
        obs, reward, terminated, truncated, info = envs.step(push)
        if terminated.any():
            break
    assert terminated.any() and not truncated.any()
    done = terminated.copy()
    assert np.all(reward[done] < -envs.unwrapped.fall_penalty + 1e-9)  # type: ignore[attr-defined]
    obs, reward, terminated, truncated, info = envs.step(push)
    assert np.all(reward[done] == 0.0) and not terminated[done].any() and not truncated[done].any()
    assert np.all(info["time"][done] == 0.0) and np.all(info["force"][done] == 0.0)
    assert np.all(np.abs(obs[done, :4]) <= 0.05)  # a fresh initial state (uniform in ±0.05)
    assert np.all(info["time"][~done] > 0.0)


def test_same_step_autoreset_reports_the_final_observation() -> None:
    envs = SegwayVectorEnv(3, autoreset_mode=AutoresetMode.SAME_STEP)
    envs.reset(seed=0)
    push = -np.ones((3, 1), dtype=np.float32)
    for _ in range(200):
        obs, _reward, terminated, _truncated, info = envs.step(push)
        if terminated.any():
            break
    done = terminated
    assert done.any() and np.array_equal(info["_final_obs"], done)
    for i in np.flatnonzero(done):
        assert abs(info["final_obs"][i][2]) > 0.6 or abs(info["final_obs"][i][0]) > 5.0  # fell or left the track
        assert np.abs(obs[i, :4]).max() <= 0.05  # already the next episode
    assert np.all(info["time"][done] == 0.0) and np.all(info["final_info"]["time"][done] > 0.0)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP


@pytest.mark.parametrize("env_id", ["Segway-v0", "SegwayMeasured-v0"])
def test_vector_api_spaces_metadata_and_seeding(env_id: str) -> None:
    """Gymnasium's vector contract: batched spaces, autoreset metadata, dtypes, seeded determinism."""
    envs = gym.make_vec(env_id, num_envs=5)
    single = gym.make(env_id)
    assert isinstance(envs.unwrapped, SegwayVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    assert envs.observation_space == batch_space(single.observation_space, 5)
    assert envs.action_space == batch_space(single.action_space, 5)
    obs, _info = envs.reset(seed=1)
    assert obs in envs.observation_space and obs.dtype == np.float32
    envs.action_space.seed(0)
    steps = []
    for _ in range(30):
        out = envs.step(envs.action_space.sample())
        assert out[0] in envs.observation_space
        assert out[1].dtype == np.float64 and out[2].dtype == np.bool_ and out[3].dtype == np.bool_
        steps.append(out[0])
    again, _ = envs.reset(seed=1)
    assert np.array_equal(obs, again)
    other, _ = envs.reset(seed=2)
    assert not np.array_equal(obs, other)
    # returned arrays are copies: mutating them cannot corrupt the env
    obs[:] = 123.0
    assert not np.array_equal(envs.step(np.zeros((5, 1), dtype=np.float32))[0], obs)
    envs.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"num_envs": 0}, "num_envs must be an integer >= 1"),
        ({"max_episode_steps": 0}, "max_episode_steps must be an integer >= 1 or None"),
        ({"autoreset_mode": AutoresetMode.DISABLED}, "autoreset_mode must be"),
        ({"autoreset_mode": "sometimes"}, "autoreset_mode must be"),
        ({"render_mode": "human"}, "render_mode must be None or 'rgb_array'"),
        ({"dt": -0.01}, "dt must be a finite number > 0"),
        ({"observe": "everything"}, "observe must be 'state' or 'measured'"),
        ({"threads": 0}, "threads must be 'auto' or an integer"),
    ],
)
def test_bad_constructor_arguments_are_rejected(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SegwayVectorEnv(**kwargs)


def test_unknown_keyword_is_an_error() -> None:
    with pytest.raises(TypeError, match="rider_mas"):
        SegwayVectorEnv(2, rider_mas=80.0)  # type: ignore[call-arg]


def test_bad_actions_seeds_and_masks_are_rejected() -> None:
    envs = SegwayVectorEnv(3)
    with pytest.raises(RuntimeError, match="call reset"):
        envs.step(np.zeros((3, 1), dtype=np.float32))
    with pytest.raises(ValueError, match="first reset must reset every row"):
        envs.reset(options={"reset_mask": np.array([True, False, False])})
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must be a real array of shape \(3, 1\)"):
        envs.step(np.zeros((2, 1), dtype=np.float32))
    with pytest.raises(ValueError, match=r"actions must be finite.*rows \[1\]"):
        envs.step(np.array([[0.0], [np.nan], [0.0]], dtype=np.float32))
    with pytest.raises(ValueError, match="seed must be None, an int or a sequence of num_envs=3"):
        envs.reset(seed=[1, 2])
    with pytest.raises(TypeError, match="seed must be None, an int or a sequence"):
        envs.reset(seed=1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": [True, False, True]})
    with pytest.raises(ValueError, match="at least one row"):
        envs.reset(options={"reset_mask": np.zeros(3, dtype=np.bool_)})
    with pytest.raises(ValueError, match="unknown reset option"):
        envs.reset(options={"rider_weight": 80.0})
    with pytest.raises(ValueError, match="rows must not repeat a row"):
        envs.reset_rows(np.array([0, 0]), [None, None], [None, None])
    with pytest.raises(ValueError, match=r"row indices in \[0, 3\)"):
        envs.reset_rows(np.array([3]), [None], [None])
    with pytest.raises(ValueError, match="one seed and one options entry per row"):
        envs.reset_rows(np.array([0, 1]), [None], [None, None])
    # finite out-of-range actions are clipped, a (n,) action is accepted as (n, 1)
    _, _, _, _, info = envs.step(np.array([5.0, -5.0, 0.5], dtype=np.float32))
    assert info["force"].tolist() == [500.0, -500.0, 250.0]


def test_registration_serves_the_vector_env() -> None:
    for env_id in ("Segway-v0", "SegwayMeasured-v0"):
        spec = gym.spec(env_id)
        assert spec.vector_entry_point == "segway_env.vector:SegwayVectorEnv"
    envs = gym.make_vec("SegwayMeasured-v0", num_envs=2, max_force=400.0)
    assert envs.unwrapped.max_force == 400.0  # type: ignore[attr-defined]
    assert envs.unwrapped.max_episode_steps == segway_env.MAX_EPISODE_STEPS  # type: ignore[attr-defined]
    assert envs.unwrapped.observe == "measured"  # type: ignore[attr-defined]


def test_segway_env_works_without_stable_baselines3() -> None:
    """The vector env needs no SB3; the adapter names the extra to install."""
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['stable_baselines3'] = None\n"
        "import gymnasium as gym, segway_env\n"
        "gym.make_vec('Segway-v0', num_envs=2).reset(seed=0)\n"
        "try:\n    import segway_env.sb3\nexcept ImportError as exc:\n    print(exc)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert 'pip install "segway-gym[train]"' in out.stdout


@pytest.mark.parametrize("rider_mass_range", [(60.0, 140.0), None], ids=["masses", "no-masses"])
def test_starts_from_one_uniform_block_are_draw_starts_bit_for_bit(rider_mass_range: Any) -> None:
    """The kernel's install from one Generator.random block == draw_starts (separate calls) + install_rows."""
    from segway_env import kernel_rows
    from segway_env.episode import draw_starts
    from segway_env.layout import ROW_INFO

    pair = [SegwayVectorEnv(40, rider_mass_range=rider_mass_range) for _ in range(2)]
    for env in pair:
        env.reset(seed=5)
    rows = np.array([3, 7, 8, 21, 39])
    blocks = [(np.zeros((len(ROW_INFO), 40)), np.zeros((40, 4))) for _ in pair]
    fused, general = pair
    fused._seed(11)
    u, noise = fused._draw_uniform(len(rows))
    t = fused._tables
    kernel_rows.install_uniform(
        rows, u, fused._d, fused._states, fused._masses, fused._k, fused._mass_stepped, fused._delay, fused._mixtures,
        fused._counts, fused._ref_index, t.times, t.r, t.rd, fused._r_now, fused._rd_now, noise,
        fused.config.noise_std, fused._obs_high, fused._obs, fused._c, *blocks[0],
    )  # fmt: skip
    general._seed(11)
    rng = general._generator()
    general._install(rows, draw_starts(general.config, rng, [{}] * len(rows)), rng, *blocks[1])
    assert fused._rng is not None and fused._rng.random() == rng.random()  # the generators end level
    for name in ("_states", "_masses", "_k", "_counts", "_ref_index", "_r_now", "_rd_now", "_obs"):
        assert np.array_equal(getattr(fused, name), getattr(general, name)), name
    cols = fused._counts[rows].max()
    assert np.array_equal(fused._mixtures[rows, :, :cols], general._mixtures[rows, :, :cols])
    assert np.array_equal(blocks[0][0], blocks[1][0]) and np.array_equal(blocks[0][1], blocks[1][1])


def test_a_rejected_action_changes_nothing() -> None:
    """A step refused for a NaN action draws nothing and moves nothing: the run continues as if it never came."""
    pair = [SegwayVectorEnv(300, sensor_noise_std=0.01) for _ in range(2)]
    rng = np.random.default_rng(2)
    actions = [rng.uniform(-1.5, 1.5, size=(300, 1)).astype(np.float32) for _ in range(60)]
    for env in pair:
        env.reset(seed=4)
    for t, a in enumerate(actions):
        if t == 30:
            bad = a.copy()
            bad[7, 0] = np.nan
            with pytest.raises(ValueError, match=r"non-finite values in rows \[7\]"):
                pair[0].step(bad)
        results = [env.step(a) for env in pair]
        assert data_equivalence(results[0], results[1], exact=True), t
