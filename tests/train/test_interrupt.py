"""SIGINT / SIGTERM at any moment of a training: a loadable checkpoint of trained steps, then exit 130."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import segway_env
from segway_env import kernel
from train import callbacks as train_callbacks
from train import cli
from train.checkpoints import latest_checkpoint
from train.cli import train
from train.config import TrainConfig, load_config
from train.interrupt import deferred_interrupts

N_ENVS, N_STEPS = 2, 64
ROLLOUT = N_ENVS * N_STEPS
ROOT = Path(__file__).resolve().parents[2]


def _config(steps: int = 4 * ROLLOUT, eval_freq: int = 0) -> TrainConfig:
    return load_config("ppo", "Segway-v0").with_overrides(
        n_timesteps=steps, n_envs=N_ENVS, eval_freq=eval_freq, checkpoint_freq=10 * steps,
        n_steps=N_STEPS, batch_size=64, n_epochs=1,
    )  # fmt: skip


def _kill(sig: int) -> None:
    os.kill(os.getpid(), sig)


def _assert_loadable_checkpoint(out: Path, cfg: TrainConfig) -> int:
    found = latest_checkpoint(out)
    assert found is not None, "no checkpoint was written"
    path, steps = found
    assert 0 <= steps <= cfg.n_timesteps
    assert steps % ROLLOUT == 0, f"{steps} steps: a thrown-away partial rollout was counted"
    model = PPO.load(path, device="cpu")
    assert model.num_timesteps == steps
    venv = DummyVecEnv([lambda: gym.make(cfg.env_id)])
    vn = VecNormalize.load(str(path.with_name(f"vecnormalize_{steps}_steps.pkl")), venv)
    action, _ = model.predict(vn.normalize_obs(np.zeros((1, 6), dtype=np.float32)), deterministic=True)
    assert np.all(np.isfinite(action))
    return steps


def _run(cfg: TrainConfig, out: Path, extra: list[Any] | None = None) -> bool:
    """Train; True if it stopped early (KeyboardInterrupt after its checkpoint)."""
    try:
        train(cfg, out, seed=0, progress_bar=False, callbacks=extra or [])
    except KeyboardInterrupt:
        return True
    return False


class _SignalAtStep(BaseCallback):
    def __init__(self, sig: int, step: int) -> None:
        super().__init__()
        self.sig, self.step = sig, step

    def _on_step(self) -> bool:
        if self.n_calls == self.step:
            _kill(self.sig)
        return True


def _after(original: Callable[..., Any], sig: int, calls: list[int], on_call: int = 1) -> Callable[..., Any]:
    """``original`` that sends ``sig`` to this process on its ``on_call``-th call, before returning."""

    def wrapped(*args: Any, **kwargs: Any) -> Any:
        calls.append(1)
        if len(calls) == on_call:
            _kill(sig)
        return original(*args, **kwargs)

    return wrapped


PHASES = ["start-up", "rollout", "update", "eval", "reset", "kernel"]


@pytest.mark.parametrize(
    "phase", [pytest.param(p, marks=pytest.mark.slow) if p == "eval" else p for p in PHASES]
)  # "eval" scores the policy on the evaluator first
def test_a_signal_in_each_phase_leaves_a_checkpoint(
    phase: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    sig = signal.SIGINT if PHASES.index(phase) % 2 else signal.SIGTERM
    cfg = _config(eval_freq=ROLLOUT if phase == "eval" else 0)
    calls: list[int] = []
    extra: list[Any] = []
    if phase == "start-up":
        monkeypatch.setattr(cli, "_make_venv", _after(cli._make_venv, sig, calls))
    elif phase == "rollout":
        extra.append(_SignalAtStep(sig, N_STEPS + 5))  # in the second rollout
    elif phase == "update":
        monkeypatch.setattr(PPO, "train", _after(PPO.train, sig, calls, on_call=2))
    elif phase == "eval":
        monkeypatch.setattr(train_callbacks, "quick_score", _after(train_callbacks.quick_score, sig, calls))
        extra = train_callbacks.evaluator_callbacks(cfg, tmp_path)
    elif phase == "reset":
        monkeypatch.setattr(segway_env.SegwayEnv, "reset", _after(segway_env.SegwayEnv.reset, sig, calls, on_call=3))
    else:
        monkeypatch.setattr(kernel, "step_single", _after(kernel.step_single, sig, calls, on_call=N_STEPS + 7))
    assert _run(cfg, tmp_path, extra), "the signal did not stop the training"
    assert calls or phase == "rollout"
    steps = _assert_loadable_checkpoint(tmp_path, cfg)
    assert steps < cfg.n_timesteps
    assert not (tmp_path / "run.json").exists()  # only a finished run has one
    assert _run(cfg, tmp_path / "again") is False  # the handlers are restored and ready for the next run


def test_resume_after_a_signal_finishes_the_run(tmp_path: Path) -> None:
    cfg = _config()
    assert _run(cfg, tmp_path, [_SignalAtStep(signal.SIGTERM, N_STEPS + 5)])
    train(cfg, tmp_path, seed=0, resume=True, progress_bar=False)
    assert latest_checkpoint(tmp_path) is not None and (tmp_path / "model.zip").is_file()


@pytest.mark.slow
def test_signals_at_50_random_moments_each_leave_a_checkpoint(tmp_path: Path) -> None:
    """SIGTERM and SIGINT alternately, at moments drawn uniformly over a whole training with evaluations."""
    cfg = _config(steps=4 * ROLLOUT, eval_freq=3 * ROLLOUT)  # start-up, 4 rollouts and updates, 1 evaluation
    for warm in ("cold", "warm"):  # the first run also compiles and scores the reference: time the second
        started = time.perf_counter()
        _run(cfg, tmp_path / warm, train_callbacks.evaluator_callbacks(cfg, tmp_path / warm))
        duration = time.perf_counter() - started
    rng = np.random.default_rng(1_000_024)
    stopped = 0
    for k, delay in enumerate(rng.uniform(0.0, duration, size=50)):
        out = tmp_path / f"run{k}"
        sig = (signal.SIGTERM, signal.SIGINT)[k % 2]
        with deferred_interrupts() as request:  # the test's own: a late signal cannot reach pytest
            timer = threading.Timer(float(delay), _kill, args=(sig,))
            timer.start()
            try:
                early = _run(cfg, out, train_callbacks.evaluator_callbacks(cfg, out))
            finally:
                timer.join()
        assert request.signum == sig
        stopped += early
        steps = _assert_loadable_checkpoint(out, cfg)
        finished = (out / "run.json").is_file() and (out / "model.zip").is_file()
        # Stopped early with a checkpoint of the steps so far, or (a signal after the last update) finished whole.
        assert (early and steps < cfg.n_timesteps and not finished) or (steps == cfg.n_timesteps and finished), (
            f"moment {k} ({delay:.2f} s): raised {early}, checkpoint at {steps} steps, finished {finished}"
        )
    assert stopped >= 25, f"only {stopped} of 50 moments fell inside the training"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("sig", "moment"),
    [(signal.SIGINT, "start-up"), (signal.SIGTERM, "rollout")],
    ids=["SIGINT-start-up", "SIGTERM-rollout"],
)
def test_the_command_exits_130_with_a_checkpoint(sig: int, moment: str, tmp_path: Path) -> None:
    """`kill` / Ctrl-C to ``segway-train``: exit status 130, a checkpoint, a hint to --resume."""
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "train.cli", "--algo", "ppo", "--timesteps", "1000000", "--n-envs", "2",
           "--out", str(out), "--no-progress", "--eval-freq", "0",
           "--hyperparams", "n_steps=64", "batch_size=64", "n_epochs=1"]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120

    def ready() -> bool:
        if moment == "start-up":  # written before the envs and the model are built
            return (out / "config.yaml").exists()
        return sum(max(0, len(p.read_text().splitlines()) - 2) for p in (out / "monitor").rglob("*.csv")) >= 3

    while not ready():
        assert proc.poll() is None and time.monotonic() < deadline, "training did not start"
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "continue with --resume" in err and "Traceback" not in err
    ckpt = latest_checkpoint(out)
    assert ckpt is not None and 0 <= ckpt[1] < 1_000_000 and ckpt[1] % ROLLOUT == 0
