"""segway-train's configuration errors name the problem and the fix (no raw YAML or TypeError tracebacks)."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from train.cli import main
from train.config import load_config, parse_overrides


def test_a_broken_yaml_override_names_the_pair_and_the_quoting() -> None:
    with pytest.raises(
        ValueError, match=r"--hyperparams 'policy_kwargs=\{net_arch: \[64, 64\]': the value is not valid YAML"
    ):
        parse_overrides(["policy_kwargs={net_arch: [64, 64]"])
    assert parse_overrides(["policy_kwargs={net_arch: [64, 64]}"]) == {"policy_kwargs": {"net_arch": [64, 64]}}


def test_timesteps_on_the_command_line_supply_a_missing_n_timesteps(tmp_path: Path) -> None:
    config = tmp_path / "ppo.yml"
    config.write_text("Segway-v0:\n  n_envs: 2\n  learning_rate: 3.0e-4\n")
    assert load_config("ppo", "Segway-v0", config, {"n_timesteps": 128}).n_timesteps == 128
    with pytest.raises(
        ValueError, match=r"has no n_timesteps; add 'n_timesteps: !!float 1e6' there or pass --timesteps"
    ):
        load_config("ppo", "Segway-v0", config)


def test_a_bad_learning_rate_is_refused_even_when_timesteps_come_from_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "ppo.yml"
    config.write_text('Segway-v0:\n  n_envs: 2\n  learning_rate: "fast"\n')
    code = main(["--algo", "ppo", "--config", str(config), "--timesteps", "128", "--out", str(tmp_path / "run")])
    assert code == 2
    assert "learning_rate must be a number or 'lin_<number>', got 'fast'" in capsys.readouterr().err


def test_every_activation_name_is_a_torch_module() -> None:
    import torch.nn as nn

    from train.config import ACTIVATIONS

    assert all(issubclass(getattr(nn, cls), nn.Module) for cls in ACTIVATIONS.values())
