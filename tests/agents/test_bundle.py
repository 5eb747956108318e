"""Self-contained model files: a model.zip alone scores as its run folder does, or is refused."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from agents import SB3Agent
from agents.bundle import bundled_run
from agents.bundle import main as bundle_main
from agents.sb3_agent import AgentLoadError
from agents.zoo import ZOO_DIR
from eval.registry import resolve_agent
from train.cli import train
from train.config import load_config

OBS = np.random.default_rng(0).normal(scale=0.2, size=(8, 6)).astype(np.float32)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run")
    cfg = load_config("ppo", "Segway-v0").with_overrides(
        n_timesteps=128, n_envs=2, eval_freq=0, checkpoint_freq=64, n_steps=64, batch_size=64, n_epochs=1
    )
    train(cfg, out, seed=0, progress_bar=False)
    return out


def test_a_trained_model_file_alone_scores_as_its_folder(run_dir: Path, tmp_path: Path) -> None:
    alone = tmp_path / "copied" / "model.zip"
    alone.parent.mkdir()
    shutil.copyfile(run_dir / "model.zip", alone)
    record = bundled_run(alone)
    assert record is not None and record["algo"] == "ppo" and record["normalize"] is True
    agent = resolve_agent(str(alone))
    assert agent.obs_normalizer is not None and agent.obs_normalizer.training is False
    assert agent.name == "copied"  # the folder's name: two model.zip on one board get two names
    np.testing.assert_array_equal(agent.predict(OBS)[0], SB3Agent.load(run_dir).predict(OBS)[0])
    checkpoint = sorted((run_dir / "checkpoints").glob("model_*_steps.zip"))[-1]
    assert bundled_run(checkpoint) is not None  # checkpoints too: ship copies them as model.zip


def test_a_zoo_model_file_copied_alone_is_refused(tmp_path: Path) -> None:
    """It used to score 0.015 instead of 0.392: raw observations for a model trained on normalised ones."""
    alone = tmp_path / "model.zip"
    shutil.copyfile(ZOO_DIR / "ppo" / "model.zip", alone)
    if bundled_run(alone) is not None:  # re-exported with its record: it loads normalised
        assert resolve_agent(str(alone)).obs_normalizer is not None
        return
    with pytest.raises(AgentLoadError, match=r"does not say whether it needs observation-normalisation") as info:
        resolve_agent(str(alone))
    assert f"python -m agents.bundle {alone} --algo ALGO" in str(info.value)


def test_the_bundle_command_makes_a_bare_model_self_contained(run_dir: Path, tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    bare = tmp_path / "bare.zip"
    PPO.load(run_dir / "model.zip", device="cpu").save(bare)  # plain SB3: no record
    with pytest.raises(AgentLoadError, match=r"agents\.bundle"):
        resolve_agent(str(bare))
    args = [str(bare), "--algo", "ppo", "--env-id", "Segway-v0", "--vecnormalize", str(run_dir / "vecnormalize.pkl")]
    assert bundle_main(args) == 0
    np.testing.assert_array_equal(resolve_agent(str(bare)).predict(OBS)[0], SB3Agent.load(run_dir).predict(OBS)[0])
    assert bundle_main([str(bare), "--algo", "sac", "--env-id", "Segway-v0", "--raw"]) == 2  # refused, file kept
    assert bundled_run(bare) == {"algo": "ppo", "env_id": "Segway-v0", "history": 0, "normalize": True}


def test_a_prefix_that_contradicts_the_file_is_refused(run_dir: Path) -> None:
    with pytest.raises(AgentLoadError, match=r"the prefix says 'sac', but .*model\.zip was written by 'ppo'"):
        resolve_agent(f"sac:{run_dir / 'model.zip'}")
    assert resolve_agent(f"ppo:{run_dir / 'model.zip'}").env_id == "Segway-v0"
    with pytest.raises(ValueError, match=r"unknown algorithm prefix 'dqn'"):
        resolve_agent(f"dqn:{run_dir / 'model.zip'}")
