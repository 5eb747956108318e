"""SegwaySB3VecEnv: the same episodes as SB3's DummyVecEnv of single envs, SB3's VecEnv protocol, PPO/SAC smoke runs."""

from __future__ import annotations

from typing import cast

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")

from stable_baselines3 import PPO, SAC  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.evaluation import evaluate_policy  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor  # noqa: E402

from segway_env.sb3 import SegwaySB3VecEnv  # noqa: E402
from segway_env.vector import SegwayVectorEnv  # noqa: E402

torch.set_num_threads(1)


@pytest.mark.parametrize("env_id", ["Segway-v0", "SegwayMeasured-v0"])
def test_adapter_matches_dummy_vec_env_exactly(env_id: str) -> None:
    """One row: observations, rewards, dones, terminal observations and TimeLimit flags equal DummyVecEnv's."""
    n = 1
    adapter = SegwaySB3VecEnv(env_id, num_envs=n, max_episode_steps=60)
    dummy = DummyVecEnv([lambda: gym.make(env_id, max_episode_steps=60) for _ in range(n)])
    adapter.seed(5)
    dummy.seed(5)
    assert np.array_equal(adapter.reset(), np.asarray(dummy.reset()))
    rng = np.random.default_rng(0)
    falls = truncations = 0
    for _ in range(600):
        actions = rng.uniform(-1.0, 1.0, size=(n, 1)).astype(np.float32)
        obs_a, rew_a, done_a, info_a = adapter.step(actions)
        obs_d, rew_d, done_d, info_d = dummy.step(actions)
        assert (
            np.array_equal(np.asarray(obs_a), np.asarray(obs_d))
            and np.array_equal(rew_a, rew_d)
            and np.array_equal(done_a, done_d)
        )
        assert rew_a.dtype == rew_d.dtype
        for i in np.flatnonzero(done_a):
            assert np.array_equal(np.asarray(info_a[i]["terminal_observation"]), info_d[i]["terminal_observation"])
            assert info_a[i]["TimeLimit.truncated"] == info_d[i]["TimeLimit.truncated"]
            truncations += info_a[i]["TimeLimit.truncated"]
            falls += not info_a[i]["TimeLimit.truncated"]
    assert falls > 0 and truncations > 0


def test_adapter_rows_are_the_vector_env_rows() -> None:
    """Many rows: the adapter's observations, rewards and dones are SegwayVectorEnv's (same-step autoreset)."""
    n = 6
    adapter = SegwaySB3VecEnv("Segway-v0", num_envs=n, max_episode_steps=40)
    vec = SegwayVectorEnv(n, autoreset_mode="SameStep", max_episode_steps=40, dt=0.01)
    adapter.seed(7)
    obs_v, _ = vec.reset(seed=7)
    assert np.array_equal(adapter.reset(), obs_v)
    rng = np.random.default_rng(1)
    for _ in range(100):
        actions = rng.uniform(-1.0, 1.0, size=(n, 1)).astype(np.float32)
        obs_a, rew_a, done_a, info_a = adapter.step(actions)
        obs_v, rew_v, term_v, trunc_v, info_v = vec.step(actions)
        assert np.array_equal(obs_a, obs_v) and np.array_equal(rew_a, rew_v.astype(np.float32))
        assert np.array_equal(done_a, term_v | trunc_v)
        for i in np.flatnonzero(done_a):
            assert np.array_equal(info_a[i]["terminal_observation"], info_v["final_obs"][i])


@pytest.mark.parametrize("env_id", ["Segway-v0", "SegwayMeasured-v0"])
def test_single_env_passes_sb3_check_env_without_warnings(env_id: str) -> None:
    """SB3's checker reports problems as warnings: each one is a failure here."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=r".*Segway\w*-v0 is out of date")  # v1 exists; v0 is not deprecated
        check_env(gym.make(env_id).unwrapped, warn=True)


def test_seeds_options_and_info_keys() -> None:
    venv = SegwaySB3VecEnv("Segway-v0", num_envs=3, info_keys=("rider_mass", "state", "cost"))
    venv.seed(2)
    venv.set_options({"rider_mass": 81.0})
    obs = venv.reset()
    assert obs.shape == (3, 6) and [info["rider_mass"] for info in venv.reset_infos] == [81.0] * 3
    # seeds and options are used once (SB3 semantics): the next reset draws new masses
    venv.reset()
    assert all(60.0 <= info["rider_mass"] <= 140.0 and info["rider_mass"] != 81.0 for info in venv.reset_infos)
    _, _, _, infos = venv.step(np.zeros((3, 1), dtype=np.float32))
    assert set(infos[0]) == {"rider_mass", "state", "cost"} and infos[0]["state"].shape == (4,)
    assert infos[1]["cost"]["effort"] == 0.0  # zero action, zero effort
    assert infos[1]["cost"]["tilt"] == venv.last_info["cost"]["tilt"][1] > 0.0
    assert np.array_equal(venv.last_info["state"][2], infos[2]["state"])
    assert venv.get_attr("max_force") == [500.0] * 3 and venv.env_is_wrapped(gym.Wrapper) == [False] * 3
    assert venv.env_method("close", indices=[0, 2]) == [None, None]


def test_adapter_errors_name_the_fix() -> None:
    with pytest.raises(ValueError, match=r"autoreset_mode=AutoresetMode\.SAME_STEP"):
        SegwaySB3VecEnv(SegwayVectorEnv(2))
    with pytest.raises(ValueError, match="info_keys has unknown keys"):
        SegwaySB3VecEnv("Segway-v0", num_envs=2, info_keys=("mass",))
    with pytest.raises(ValueError, match="either a SegwayVectorEnv or an env id"):
        SegwaySB3VecEnv(SegwayVectorEnv(2, autoreset_mode="SameStep"), num_envs=2)
    with pytest.raises(TypeError, match="env must be an env id or a SegwayVectorEnv"):
        SegwaySB3VecEnv(3)  # type: ignore[arg-type]
    venv = SegwaySB3VecEnv("Segway-v0", num_envs=2)
    with pytest.raises(ValueError, match="must address all rows"):
        venv.set_attr("max_force", 400.0, indices=[0])
    with pytest.raises(
        AttributeError, match=r"configuration is frozen.*SegwaySB3VecEnv\(env_id, num_envs, max_force=\.\.\.\)"
    ):
        venv.set_attr("max_force", 400.0)


@pytest.mark.slow
def test_ppo_and_sac_train_and_evaluate_on_the_adapter() -> None:
    """Short smoke runs: the models learn without error and evaluate_policy scores them."""
    venv = VecMonitor(SegwaySB3VecEnv("Segway-v0", num_envs=4))
    ppo = PPO("MlpPolicy", venv, n_steps=64, batch_size=128, n_epochs=1, seed=0, device="cpu")
    ppo.learn(512)
    mean, std = cast(tuple[float, float], evaluate_policy(ppo, venv, n_eval_episodes=4, deterministic=True))
    assert np.isfinite(mean) and np.isfinite(std) and mean < 0.0  # every reward is a cost
    sac = SAC("MlpPolicy", venv, learning_starts=64, batch_size=64, train_freq=8, seed=0, device="cpu")
    sac.learn(200)
    action, _ = sac.predict(np.asarray(venv.reset()), deterministic=True)
    assert action.shape == (4, 1) and np.all(np.abs(action) <= 1.0)
