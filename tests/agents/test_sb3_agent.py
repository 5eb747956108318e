"""SB3Agent loading errors and the shipped zoo."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import segway_env  # noqa: F401
from agents import AgentLoadError, SB3Agent
from agents.zoo import load_zoo_agent, zoo_names


def test_missing_directory_and_files(tmp_path: Path) -> None:
    with pytest.raises(AgentLoadError, match="is not a directory"):
        SB3Agent.load(tmp_path / "nope")
    with pytest.raises(AgentLoadError, match=r"run\.json is missing"):
        SB3Agent.load(tmp_path)
    (tmp_path / "run.json").write_text(json.dumps({"algo": "ppo", "env_id": "Segway-v0"}))
    with pytest.raises(AgentLoadError, match=r"model\.zip is missing"):
        SB3Agent.load(tmp_path)


def test_corrupt_model_file_gives_a_clear_error(tmp_path: Path) -> None:
    (tmp_path / "run.json").write_text(json.dumps({"algo": "ppo", "env_id": "Segway-v0"}))
    (tmp_path / "model.zip").write_bytes(b"this is not a zip file")
    with pytest.raises(
        AgentLoadError, match=r"model\.zip is not a loadable SB3 model: truncated or not a zip file \(BadZipFile"
    ):
        SB3Agent.load(tmp_path)


def test_bad_run_json(tmp_path: Path) -> None:
    (tmp_path / "run.json").write_text("{not json")
    with pytest.raises(AgentLoadError, match="not valid JSON"):
        SB3Agent.load(tmp_path)
    (tmp_path / "run.json").write_text(json.dumps({"algo": "dqn", "env_id": "Segway-v0"}))
    with pytest.raises(AgentLoadError, match="algo must be one of"):
        SB3Agent.load(tmp_path)


def test_unknown_zoo_name() -> None:
    with pytest.raises(AgentLoadError, match="no zoo agent 'nope'"):
        load_zoo_agent("nope")


@pytest.mark.parametrize("name", zoo_names())
def test_zoo_agent_keeps_the_nominal_rider_upright(name: str) -> None:
    agent = load_zoo_agent(name)
    env = gym.make(agent.env_id, rider_mass_range=None)
    obs, _ = env.reset(seed=0, options={"reference": "step"})
    state, start = None, np.ones(1, dtype=bool)
    for _ in range(1000):
        action, state = agent.predict(obs[None], state=state, episode_start=start)
        start = np.zeros(1, dtype=bool)
        obs, _, terminated, truncated, info = env.step(action[0])
        assert not terminated, f"{name} let the nominal rider fall at t = {info['time']:.2f} s"
        if truncated:
            break
    assert truncated


def _copy_entry(name: str, dest: Path) -> Path:
    import shutil

    from agents.zoo import ZOO_DIR

    shutil.copytree(ZOO_DIR / name, dest)
    return dest


@pytest.mark.parametrize("keep", [0.1, 0.5, 0.99])
def test_truncated_model_file_is_a_named_error(keep: float, tmp_path: Path) -> None:
    run = _copy_entry("sac", tmp_path / "run")
    data = (run / "model.zip").read_bytes()
    (run / "model.zip").write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(AgentLoadError, match=r"model\.zip is (incomplete|not a loadable SB3 model: truncated)"):
        SB3Agent.load(run)


@pytest.mark.parametrize("wrong", ["ppo", "td3", "recurrent_ppo"])
def test_run_json_naming_the_wrong_algorithm_is_a_named_error(wrong: str, tmp_path: Path) -> None:
    run = _copy_entry("sac", tmp_path / "run")
    meta = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**meta, "algo": wrong}))
    with pytest.raises(AgentLoadError, match=rf"names the algorithm '{wrong}', but .*model\.zip was written by 'sac'"):
        SB3Agent.load(run)


def test_a_model_file_is_loaded_with_the_statistics_beside_it() -> None:
    """`segway-eval --agent agents/zoo/sac/model.zip` used to score the bare model (0.015 instead of 0.225)."""
    from agents.zoo import ZOO_DIR
    from eval.registry import resolve_agent

    agent = resolve_agent(str(ZOO_DIR / "sac" / "model.zip"))
    assert agent.obs_normalizer is not None and agent.obs_normalizer.training is False
    reference = SB3Agent.load(ZOO_DIR / "sac")
    obs = np.random.default_rng(0).normal(scale=0.2, size=(8, 6)).astype(np.float32)
    np.testing.assert_array_equal(agent.predict(obs)[0], reference.predict(obs)[0])


def _strip_bundle(model_zip: Path) -> None:
    """Make ``model_zip`` a bare SB3 file: drop the ``segway-gym/`` members :mod:`agents.bundle` adds."""
    import zipfile

    with zipfile.ZipFile(model_zip) as source:
        members = [(i, source.read(i.filename)) for i in source.infolist() if not i.filename.startswith("segway-gym/")]
    with zipfile.ZipFile(model_zip, "w", zipfile.ZIP_DEFLATED) as target:
        for info, data in members:
            target.writestr(info, data)


def test_a_model_file_whose_statistics_cannot_be_attached_is_refused_with_the_command(tmp_path: Path) -> None:
    from eval.registry import resolve_agent

    run = _copy_entry("sac", tmp_path / "run")
    (run / "run.json").unlink()
    _strip_bundle(run / "model.zip")  # a file from before agents.bundle, or from plain SB3
    with pytest.raises(AgentLoadError, match=r"vecnormalize\.pkl\) but no run\.json") as info:
        resolve_agent(str(run / "model.zip"))
    assert f"""echo '{{"algo": "sac", "env_id": "Segway-v0"}}' > {run}/run.json""" in str(info.value)
    assert f"segway-eval --agent {run} ..." in str(info.value)
    ckpt = tmp_path / "ckpt"
    ckpt.mkdir()
    (run / "model.zip").rename(ckpt / "model_100_steps.zip")
    (run / "vecnormalize.pkl").rename(ckpt / "vecnormalize_100_steps.pkl")
    with pytest.raises(AgentLoadError, match=r"statistics beside it \(vecnormalize_100_steps\.pkl\)") as info:
        resolve_agent(str(ckpt / "model_100_steps.zip"))
    assert f"cp {ckpt}/vecnormalize_100_steps.pkl {ckpt}/agent/vecnormalize.pkl" in str(info.value)
