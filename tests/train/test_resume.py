"""--resume: refused with other settings than the run's (its length may change); run.json totals every segment."""

from __future__ import annotations

import json
import signal
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

sys.path.insert(0, str(Path(__file__).parent))

from test_interrupt import ROLLOUT, _config, _run, _SignalAtStep

from train.cli import main, train


@pytest.fixture
def interrupted(tmp_path: Path) -> Path:
    assert _run(_config(), tmp_path, [_SignalAtStep(signal.SIGTERM, 70)])
    return tmp_path


@pytest.mark.parametrize(
    ("args", "changed"),
    [
        (["--algo", "sac"], "algo 'ppo' -> 'sac'"),
        (["--algo", "ppo", "--env", "SegwayMeasured-v0"], "env_id 'Segway-v0' -> 'SegwayMeasured-v0'"),
        (["--algo", "ppo", "--hyperparams", "policy_kwargs={net_arch: [8]}"], "policy_kwargs"),
        # the loaded model keeps its own hyperparameters and statistics: a new value would be ignored
        (["--algo", "ppo", "--hyperparams", "max_grad_norm=50"], "hyperparams"),
        (["--algo", "ppo", "--hyperparams", "normalize_kwargs={norm_reward: false}"], "normalize_kwargs"),
    ],
)
def test_resume_with_other_settings_is_refused_by_name(
    interrupted: Path, args: list[str], changed: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main([*args, "--resume", "--out", str(interrupted), "--no-progress", "--timesteps", str(4 * ROLLOUT),
                 "--n-envs", "2"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2, err
    assert "--resume: the run in" in err and changed in err and "--algo ppo --env Segway-v0" in err
    assert "Traceback" not in err


def test_run_json_totals_every_segment(interrupted: Path) -> None:
    cfg = _config()
    for step in (40, 70):  # two more interruptions, then the run finishes
        assert _run_resumed(cfg, interrupted, _SignalAtStep(signal.SIGINT, step))
    train(cfg, interrupted, seed=0, resume=True, progress_bar=False)
    segments = json.loads((interrupted / "segments.json").read_text())
    run = json.loads((interrupted / "run.json").read_text())
    assert len(segments) == run["segments"] == 4
    assert run["wall_seconds"] == pytest.approx(sum(s["wall_seconds"] for s in segments), abs=0.02)
    assert segments[-1]["to_steps"] == run["timesteps"] == cfg.n_timesteps
    trained = sum(s["to_steps"] - s["from_steps"] for s in segments)
    assert trained == cfg.n_timesteps  # each segment starts where the last checkpoint ended
    assert run["steps_per_second"] == pytest.approx(trained / run["wall_seconds"], rel=0.01)


def _run_resumed(cfg: object, out: Path, callback: object) -> bool:
    try:
        train(cfg, out, seed=0, resume=True, progress_bar=False, callbacks=[callback])  # type: ignore[arg-type]
    except KeyboardInterrupt:
        return True
    return False


def test_keep_checkpoints_keeps_the_newest(tmp_path: Path) -> None:
    cfg = _config().with_overrides(checkpoint_freq=ROLLOUT)
    train(cfg, tmp_path, seed=0, progress_bar=False, keep_checkpoints=2)
    kept = sorted(int(p.name.split("_")[1]) for p in (tmp_path / "checkpoints").glob("model_*_steps.zip"))
    assert kept == [3 * ROLLOUT, 4 * ROLLOUT]
    assert sorted(p.name for p in (tmp_path / "checkpoints").glob("vecnormalize_*")) == [
        f"vecnormalize_{k}_steps.pkl" for k in kept
    ]


def test_resume_may_change_the_length_and_the_checkpoint_interval(interrupted: Path) -> None:
    cfg = _config().with_overrides(n_timesteps=5 * ROLLOUT, checkpoint_freq=ROLLOUT)
    train(cfg, interrupted, seed=0, resume=True, progress_bar=False)
    assert json.loads((interrupted / "run.json").read_text())["timesteps"] == 5 * ROLLOUT
