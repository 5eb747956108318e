"""A residual PPO run: its records name the base law, and its agent is lqr-ff plus the policy, kind hybrid."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import segway_env  # noqa: F401 - registers the ids
from agents import SB3Agent
from agents.bundle import load_bundled
from baselines import LQRFeedForwardAgent
from baselines.residual import ResidualLaw
from eval.registry import agent_kind, resolve_agent
from train.cli import train
from train.config import load_config

_RESIDUAL = {"residual": "lqr-ff", "residual_scale": 0.5}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A PPO run of a few hundred steps on the residual task: a policy that is still near its initialisation."""
    cfg = load_config("ppo", "SegwayTrain-v0").with_overrides(
        n_timesteps=256, n_envs=2, n_steps=64, batch_size=64, n_epochs=1, checkpoint_freq=128, env_kwargs=_RESIDUAL
    )
    out = tmp_path_factory.mktemp("residual") / "run"
    train(cfg, out, seed=0, progress_bar=False, command="test")
    return out


def _v0_observations(seed: int) -> np.ndarray:
    env = gym.make("Segway-v0")
    agent = LQRFeedForwardAgent()
    obs, _ = env.reset(seed=seed, options={"reference": "step"})
    seen = [obs]
    for _ in range(200):
        obs, *_ = env.step(agent.predict(obs)[0])
        seen.append(obs)
    return np.stack(seen)


def test_the_run_records_the_base_law_and_the_kind(run_dir: Path) -> None:
    run = json.loads((run_dir / "run.json").read_text())
    assert run["residual"] == {"law": "lqr-ff", "scale": 0.5} and run["kind"] == "hybrid"
    agent = SB3Agent.load(run_dir)
    assert agent.residual == ResidualLaw("lqr-ff", 0.5) and agent.kind == "hybrid"
    assert agent.env_id == "Segway-v0" and agent.formulation == "SegwayTrain-v0"
    assert agent_kind(str(run_dir), resolve_agent(str(run_dir))) == "hybrid"
    bundled = load_bundled(run_dir / "model.zip")  # the model file alone knows its base law too
    assert bundled.residual == agent.residual


def test_a_fresh_residual_policy_scores_nearly_lqr_ffs_actions(run_dir: Path) -> None:
    """PPO's initial mean action is ~0.01 (orthogonal init, gain 0.01): the agent is lqr-ff to within s × that."""
    agent = SB3Agent.load(run_dir)
    obs = _v0_observations(seed=1_000_000)
    expected, _ = LQRFeedForwardAgent().predict(obs)
    got, _ = agent.predict(obs)
    assert got.shape == expected.shape
    assert np.max(np.abs(got - expected)) < 0.5 * 0.1
    single, _ = agent.predict(obs[0])
    assert single.shape == (1,) and single[0] == pytest.approx(got[0, 0], abs=1e-6)


def test_a_residual_needs_a_memoryless_state_model(run_dir: Path) -> None:
    agent = SB3Agent.load(run_dir)
    with pytest.raises(ValueError, match="needs a memoryless model on -v1 state observations"):
        SB3Agent(agent.model, "SegwayMeasured-v0", formulation="SegwayMeasured-v1", residual=agent.residual)
    with pytest.raises(ValueError, match="needs a memoryless model"):
        SB3Agent(agent.model, "Segway-v0", residual=agent.residual)


def test_a_run_record_with_a_residual_on_another_env_is_refused(run_dir: Path, tmp_path: Path) -> None:
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(run_dir, copy)
    run = json.loads((copy / "run.json").read_text())
    (copy / "run.json").write_text(json.dumps({**run, "env_id": "Segway-v0"}))
    with pytest.raises(ValueError, match="needs a memoryless model on -v1 state observations"):
        SB3Agent.load(copy)
    (copy / "run.json").write_text(json.dumps({**run, "residual": {"law": "pid"}}))
    with pytest.raises(ValueError, match="residual must be one of"):
        SB3Agent.load(copy)
