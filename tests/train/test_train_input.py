"""segway-train refuses bad input before any env is built: hyperparameters, YAML, seeds and --out."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import train.cli
from train.config import TrainConfig, load_config
from train.hyperparam_checks import HyperparameterError, HyperparameterTypeError, check_hyperparameter


@pytest.fixture
def no_training(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """Replace the training itself: these tests must fail before it, and say so if they do not."""
    calls: list[Any] = []
    monkeypatch.setattr(train.cli, "train", lambda *a, **k: calls.append(a) or Path("model.zip"))
    return calls


def _main(tmp_path: Path, *args: str) -> int:
    return train.cli.main(["--algo", "ppo", "--out", str(tmp_path / "run"), "--no-progress", *args])


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("batch_size=-5", "batch_size must be an integer >= 2, got -5"),
        ("n_steps=0", "n_steps must be an integer >= 1, got 0"),
        ("batch_size=1.5", "batch_size must be an integer >= 2, got 1.5 (float)"),
        ("gamma=1.5", "gamma must be a number in (0, 1], got 1.5"),
        ("gae_lambda=-0.1", "gae_lambda must be a number in [0, 1], got -0.1"),
        ("learning_rate=0", "learning_rate must be a number > 0 or 'lin_<number>'"),
        ("n_epochs=true", "n_epochs must be an integer >= 1, got True (bool)"),
        ("batch_size=5000", "batch_size (5000) must be <= n_steps x n_envs (512 x 8)"),
    ],
)
def test_bad_hyperparameters_are_refused_before_training(
    override: str, message: str, tmp_path: Path, no_training: list[Any], capsys: pytest.CaptureFixture[str]
) -> None:
    assert _main(tmp_path, "--hyperparams", override) == 2
    err = capsys.readouterr().err
    assert message in err and "fix" in err, err
    assert not no_training


def test_the_error_classes_are_value_and_type_errors() -> None:
    with pytest.raises(TypeError, match="batch_size"):
        check_hyperparameter("sac", "batch_size", "64")
    with pytest.raises(ValueError, match=r"tau must be a number in \(0, 1\], got 0.0"):
        check_hyperparameter("sac", "tau", 0.0)
    assert issubclass(HyperparameterTypeError, HyperparameterError)


def test_numpy_scalars_are_numbers_and_booleans_are_not() -> None:
    cfg = TrainConfig(
        algo="ppo",
        env_id="Segway-v0",
        n_timesteps=np.int64(1000),  # type: ignore[arg-type]
        n_envs=np.int32(2),  # type: ignore[arg-type]
        hyperparams={"gamma": np.float32(0.99), "n_steps": np.int64(64), "batch_size": 64},
    )
    assert type(cfg.n_timesteps) is int and cfg.n_timesteps == 1000 and cfg.n_envs == 2
    assert TrainConfig(algo="ppo", env_id="Segway-v0", n_timesteps=2e5).n_timesteps == 200_000  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="n_envs must be an integer >= 1, got True"):
        TrainConfig(algo="ppo", env_id="Segway-v0", n_timesteps=10, n_envs=True)
    with pytest.raises(TypeError, match="normalize must be true or false, got 1"):
        TrainConfig(algo="ppo", env_id="Segway-v0", n_timesteps=10, normalize=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"normalize_kwargs.gamma must be a number in \(0, 1\], got 2"):
        TrainConfig(algo="ppo", env_id="Segway-v0", n_timesteps=10, normalize=True, normalize_kwargs={"gamma": 2})


def test_broken_yaml_names_the_file_and_the_line(
    tmp_path: Path, no_training: list[Any], capsys: pytest.CaptureFixture[str]
) -> None:
    conf = tmp_path / "broken.yml"
    conf.write_text("Segway-v0:\n  n_timesteps: 1000\n  policy_kwargs: {net_arch: [64, 64]\n  gamma: 0.99\n")
    assert _main(tmp_path, "--config", str(conf)) == 2
    err = capsys.readouterr().err
    assert f"{conf}, line 4, column" in err and "not valid YAML" in err and "<unicode string>" not in err, err
    with pytest.raises(ValueError, match=r"the entry 'Segway-v0' must be a mapping"):
        conf.write_text("Segway-v0: 3\n")
        load_config("ppo", "Segway-v0", conf)
    assert not no_training


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "--seed must be an integer in [0, 4294967295], got -1"),
        (["--seed", "x"], "--seed must be an integer in [0, 4294967295], got 'x'"),
        (["--timesteps", "0"], "--timesteps must be an integer >= 1, got 0"),
        (["--n-envs", "-2"], "--n-envs must be an integer >= 1, got -2"),
        (["--eval-freq", "-1"], "--eval-freq must be an integer >= 0, got -1"),
    ],
)
def test_integer_options_are_checked_by_argparse(
    args: list[str], message: str, tmp_path: Path, no_training: list[Any], capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        _main(tmp_path, *args)
    assert exit_info.value.code == 2 and message in capsys.readouterr().err
    assert not no_training


def test_out_below_a_file_is_refused_before_training(
    tmp_path: Path, no_training: list[Any], capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("x")
    rc = train.cli.main(["--algo", "ppo", "--out", str(tmp_path / "file" / "run"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "segway-train: error: --out" in err and "is a file, so no folder can be created" in err
    assert not no_training


def test_shipped_configs_pass_the_checks() -> None:
    for algo, env_id in [("ppo", "Segway-v0"), ("sac", "Segway-v0"), ("td3", "Segway-v0")]:
        assert load_config(algo, env_id).n_timesteps >= 10_000
