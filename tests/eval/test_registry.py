"""Agent registry and scenario lookup: helpful errors, user agents, SB3 model files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from eval_test_agents import GainAgent

from eval.registry import agent_env_id, agent_names, make_agent, register_agent, resolve_agent
from eval.scenarios import SCENARIO_NAMES, get_scenario


def test_classical_agents_are_registered() -> None:
    names = agent_names()
    for n in ("lqr", "kalman-lqr", "mrac", "pid"):
        assert n in names
    assert agent_env_id(make_agent("kalman-lqr")) == "SegwayMeasured-v0"
    assert agent_env_id(make_agent("lqr")) == "Segway-v0"


def test_unknown_agent_suggests_a_close_name() -> None:
    with pytest.raises(ValueError, match=r"unknown agent 'mrca'\. Did you mean 'mrac'.*Registered agents: lqr"):
        make_agent("mrca")
    with pytest.raises(ValueError, match=r"Did you mean 'kalman-lqr'"):
        resolve_agent("kalman_lqr")


def test_unknown_scenario_suggests_a_close_name() -> None:
    with pytest.raises(ValueError, match=r"unknown scenario 'mass_sweep'\. Did you mean 'mass-sweep'"):
        get_scenario("mass_sweep")
    with pytest.raises(ValueError, match="Known scenarios: " + ", ".join(SCENARIO_NAMES)):
        get_scenario("xyz")


def test_register_rejects_duplicates_and_bad_names() -> None:
    with pytest.raises(ValueError, match="already registered"):
        register_agent("lqr", GainAgent)
    with pytest.raises(ValueError, match="without spaces"):
        register_agent("my agent", GainAgent)
    register_agent("test-gain", GainAgent, overwrite=True)
    assert isinstance(make_agent("test-gain"), GainAgent)


def test_objects_and_module_attributes_resolve() -> None:
    agent = GainAgent()
    assert resolve_agent(agent) is agent
    lqr = resolve_agent("baselines:LQRAgent")  # a class: built with its defaults
    assert hasattr(lqr, "predict") and agent_env_id(lqr) == "Segway-v0"
    with pytest.raises(TypeError, match="has no predict"):
        resolve_agent(object())
    with pytest.raises(ValueError, match="no attribute"):
        resolve_agent("baselines:NoSuchAgent")


def test_agent_without_env_id_is_told_how_to_declare_one() -> None:
    class Anon:
        def predict(self, observation, state=None, episode_start=None, deterministic=False):  # type: ignore[no-untyped-def]
            return np.zeros((len(observation), 1), np.float32), None

    with pytest.raises(ValueError, match=r"declares no env_id; set agent\.env_id"):
        agent_env_id(Anon())


@pytest.mark.slow
def test_an_sb3_model_file_is_an_agent(tmp_path: Path) -> None:
    torch = pytest.importorskip("torch")
    torch.set_num_threads(1)
    sb3 = pytest.importorskip("stable_baselines3")
    import gymnasium as gym

    model = sb3.PPO("MlpPolicy", gym.make("Segway-v0"), n_steps=64, batch_size=64, seed=0, device="cpu")
    path = tmp_path / "tiny.zip"
    model.save(path)
    with pytest.raises(ValueError, match=r"agents\.bundle"):  # a bare file does not say whether it needs statistics
        resolve_agent(str(path))
    from agents.bundle import main as bundle

    assert bundle([str(path), "--algo", "ppo", "--env-id", "Segway-v0", "--raw"]) == 0
    for spec in (str(path), f"ppo:{path}"):
        agent = resolve_agent(spec)
        assert agent.env_id == "Segway-v0" and agent.name == "tiny"
        action, _ = agent.predict(np.zeros((3, 6), np.float32), deterministic=True)
        assert action.shape == (3, 1)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        resolve_agent(str(tmp_path / "missing.zip"))
    # A run directory (segway-train --out / zoo layout) loads through agents.SB3Agent.
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    model.save(run_dir / "model.zip")
    (run_dir / "run.json").write_text('{"algo": "ppo", "env_id": "Segway-v0"}')
    agent = resolve_agent(str(run_dir))
    assert agent.env_id == "Segway-v0" and agent.name == "run"
    assert resolve_agent(str(run_dir)).predict(np.zeros((2, 6), np.float32))[0].shape == (2, 1)


def test_the_white_noise_kalman_variant_is_the_filter_without_the_terrain_state() -> None:
    white, full = make_agent("kalman-lqr-white"), make_agent("kalman-lqr")
    assert (white.process_noise_std, white.push_noise_std, white.slope_noise_std) == (25.0, 50.0, 0.0)
    assert full.slope_noise_std > 0.0 and agent_env_id(white) == "SegwayMeasured-v0"
    assert np.array_equal(white.K, full.K)  # the same gain, which the white row applies through the MPC
    assert (white.regulator, full.regulator) == ("mpc", "lqr")


def test_the_feed_forward_kalman_variant_adds_the_rate_reference_to_the_white_filter() -> None:
    ff, white = make_agent("kalman-lqr-ff"), make_agent("kalman-lqr-white")
    assert ff.feed_forward and not white.feed_forward and np.array_equal(ff.M, white.M)
    obs = np.array([[0.1, 0.02, 0.3, 0.4]])  # y_x, y_θ, r, ṙ
    a_ff, _ = ff.predict(obs)
    a_white, _ = white.predict(obs)
    # The gain acts on ẋ − ṙ: the action grows by K_2 ṙ / F_max (lqr-ff's feed-forward).
    # float32 actions: to 1e-6
    assert float(a_ff[0, 0] - a_white[0, 0]) == pytest.approx(ff.K[0, 1] * 0.4 / ff.max_force, rel=1e-6)
