"""segway-train: smoke runs per algorithm, resume, Ctrl-C checkpoint, typed config errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from agents import SB3Agent
from train.checkpoints import latest_checkpoint
from train.cli import main, train
from train.config import TrainConfig, load_config, parse_overrides

SMOKE = {
    "ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
    "sac": {"learning_starts": 50, "batch_size": 32, "buffer_size": 1000},
    "td3": {"learning_starts": 50, "batch_size": 32, "buffer_size": 1000},
    "recurrent_ppo": {"n_steps": 32, "batch_size": 64, "n_epochs": 1},
}
ENV = {"ppo": "Segway-v0", "sac": "Segway-v0", "td3": "Segway-v0", "recurrent_ppo": "SegwayMeasured-v0"}


def _smoke_config(algo: str, steps: int = 256) -> TrainConfig:
    return load_config(algo, ENV[algo]).with_overrides(
        n_timesteps=steps,
        n_envs=2 if algo in ("ppo", "recurrent_ppo") else 1,
        eval_freq=0,
        checkpoint_freq=128,
        **SMOKE[algo],
    )


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3", "recurrent_ppo"])
def test_smoke_training_save_load_identical_actions(algo: str, tmp_path: Path) -> None:
    cfg = _smoke_config(algo)
    model_path = train(cfg, tmp_path, seed=0, progress_bar=False, command="test")
    assert model_path.is_file()
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["algo"] == algo and run["timesteps"] >= 256 and run["env_id"] == ENV[algo]
    for name in ("config.yaml", "env_spec.json", "training_curve.png", "command.txt"):
        assert (tmp_path / name).is_file(), name
    assert (tmp_path / "vecnormalize.pkl").is_file()
    a, b = SB3Agent.load(tmp_path), SB3Agent.load(tmp_path)
    obs = np.random.default_rng(0).normal(scale=0.1, size=(5, 6 if ENV[algo] == "Segway-v0" else 4)).astype(np.float32)
    act_a, state_a = a.predict(obs)
    act_b, _ = b.predict(obs)
    np.testing.assert_array_equal(act_a, act_b)
    assert act_a.shape == (5, 1) and np.all(np.abs(act_a) <= 1.0)
    if algo == "recurrent_ppo":
        assert state_a is not None
        assert np.shape(state_a[0])[1] == 5
        _, carried = a.predict(obs, state=state_a, episode_start=np.zeros(5, dtype=bool))
        assert not np.array_equal(carried[0], state_a[0]), "the LSTM state must move on when it is carried"
        reset, state_reset = a.predict(obs, state=state_a, episode_start=np.ones(5, dtype=bool))
        np.testing.assert_array_equal(reset, act_a)  # episode_start drops the carried state: as from scratch
        np.testing.assert_array_equal(state_reset[0], state_a[0])


def test_resume_continues_the_step_count(tmp_path: Path) -> None:
    cfg = _smoke_config("ppo", steps=256)
    train(cfg, tmp_path, seed=0, progress_bar=False)
    assert latest_checkpoint(tmp_path) is not None
    ckpt = latest_checkpoint(tmp_path)
    assert ckpt is not None and ckpt[1] >= 256
    with pytest.raises(FileExistsError, match="--resume"):
        train(cfg, tmp_path, seed=0, progress_bar=False)
    train(cfg.with_overrides(n_timesteps=512), tmp_path, seed=0, resume=True, progress_bar=False)
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["timesteps"] >= 512
    assert latest_checkpoint(tmp_path)[1] >= 512  # type: ignore[index]
    # the curve keeps both segments: steps count on from the resumed checkpoint
    from train.curve import monitor_returns

    assert len([p for p in (tmp_path / "monitor").iterdir() if p.is_dir()]) == 2
    steps, _ = monitor_returns(tmp_path)
    assert steps.max() > ckpt[1] and steps.min() < ckpt[1]


def test_resume_without_checkpoint_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        train(_smoke_config("ppo"), tmp_path, seed=0, resume=True, progress_bar=False)


def test_keyboard_interrupt_saves_a_checkpoint(tmp_path: Path) -> None:
    from stable_baselines3.common.callbacks import BaseCallback

    class Interrupt(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps >= 100:
                raise KeyboardInterrupt
            return True

    with pytest.raises(KeyboardInterrupt):
        train(_smoke_config("ppo", steps=10_000), tmp_path, seed=0, progress_bar=False, callbacks=[Interrupt()])
    ckpt = latest_checkpoint(tmp_path)
    assert ckpt is not None and 100 <= ckpt[1] < 10_000
    assert not (tmp_path / "run.json").exists()
    assert not list(tmp_path.rglob("*.tmp"))  # nothing half-written


def test_cli_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(
        [
            "--algo",
            "ppo",
            "--timesteps",
            "128",
            "--n-envs",
            "2",
            "--out",
            str(tmp_path / "run"),
            "--no-progress",
            "--eval-freq",
            "0",
            "--hyperparams",
            "n_steps=64",
            "batch_size=64",
            "n_epochs=1",
        ]
    )
    assert rc == 0 and "saved" in capsys.readouterr().out
    assert json.loads((tmp_path / "run" / "run.json").read_text())["command"].startswith("segway-train --algo ppo")


def test_cli_rejects_unknown_hyperparameter(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["--algo", "ppo", "--out", str(tmp_path), "--hyperparams", "learning_rat=1e-3"])
    assert rc == 2
    assert "unknown hyperparameter 'learning_rat' for ppo; did you mean 'learning_rate'?" in capsys.readouterr().err


def test_config_validation() -> None:
    with pytest.raises(ValueError, match="algo must be one of"):
        TrainConfig(algo="dqn", env_id="Segway-v0", n_timesteps=10)
    with pytest.raises(ValueError, match="n_envs must be an integer >= 1, got 0"):
        TrainConfig(algo="ppo", env_id="Segway-v0", n_timesteps=10, n_envs=0)
    with pytest.raises(ValueError, match="set by segway-train itself"):
        TrainConfig(algo="ppo", env_id="Segway-v0", n_timesteps=10, hyperparams={"seed": 3})
    with pytest.raises(
        ValueError, match=r"no entry for env id .SegwayMeasured-v1.; entries: .*did you mean .SegwayMeasured-v0."
    ):
        load_config("ppo", "SegwayMeasured-v1")
    with pytest.raises(ValueError, match="activation_fn must be one of"):
        TrainConfig(algo="ppo", env_id="Segway-v0", n_timesteps=10, policy_kwargs={"activation_fn": "swish"})
    with pytest.raises(ValueError, match="'lin_<number>'"):
        TrainConfig(algo="ppo", env_id="Segway-v0", n_timesteps=10, hyperparams={"learning_rate": "cos_1"})


def test_shipped_configs_are_valid() -> None:
    for algo, env_id in ENV.items():
        cfg = load_config(algo, env_id)
        assert cfg.n_timesteps >= 10_000


def test_parse_overrides() -> None:
    assert parse_overrides(["learning_rate=1e-3", "n_steps=256", "use_sde=true", "learning_rate=lin_3e-4"]) == {
        "learning_rate": "lin_3e-4",
        "n_steps": 256,
        "use_sde": True,
    }
    with pytest.raises(ValueError, match="key=value"):
        parse_overrides(["oops"])


@pytest.mark.slow
def test_zoo_export_writes_a_loadable_entry_with_its_evaluation(tmp_path: Path) -> None:
    from agents.zoo import ZOO_DIR
    from train.ship import export_run
    from train.zoo import ZOO

    run = tmp_path / "run"
    train(_smoke_config("ppo", steps=128), run, seed=0, progress_bar=False)
    entry = export_run(run, "smoke", zoo_dir=tmp_path / "zoo", episodes=1, validation_episodes=2)
    for name in ("model.zip", "vecnormalize.pkl", "run.json", "config.yaml", "training_curve.png", "evaluation.json"):
        assert (entry / name).is_file(), name
    selection = json.loads((entry / "selection.json").read_text())
    steps = [c["timesteps"] for c in selection["checkpoints"]]
    assert selection["selected_timesteps"] in steps and len(steps) == len(
        list((run / "checkpoints").glob("model_*.zip"))
    )
    best = max(selection["checkpoints"], key=lambda c: c["validation_return"])
    assert best["timesteps"] == selection["selected_timesteps"]
    evaluation = json.loads((entry / "evaluation.json").read_text())
    assert evaluation["agent"]["agent"] == "smoke" and evaluation["mrac"]["score"] == pytest.approx(1.0)
    assert set(evaluation["agent"]["scenarios"]) >= {"step", "push", "mass-sweep"}
    assert SB3Agent.load(entry).env_id == "Segway-v0"
    # the recipe names every shipped entry, and nothing is shipped without a recipe
    shipped = {p.name for p in ZOO_DIR.iterdir() if (p / "run.json").is_file()}
    assert shipped <= {e.name for e in ZOO}
