"""Training throughput: PPO and SAC steps per second on SB3's ``DummyVecEnv`` and on ``SegwaySB3VecEnv``."""

from __future__ import annotations

import functools
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass

import gymnasium as gym

import segway_env  # noqa: F401 - registers the ids

__all__ = ["TrainingResult", "measure_training"]

VEC_ENVS = ("DummyVecEnv", "SegwaySB3VecEnv")


@dataclass(frozen=True)
class TrainingResult:
    """Steps/s of ``learn`` (collection and updates) per ``(algorithm, num_envs, VecEnv)``."""

    sps: dict[tuple[str, int, str], float]
    timesteps: dict[str, int]
    rounds: int


def measure_training(
    sizes: Sequence[int] = (8, 64), ppo_steps: int = 8192, sac_steps: int = 2048, rounds: int = 2, seed: int = 0
) -> TrainingResult | None:
    """PPO and SAC ``learn`` on both VecEnvs at each size, one torch thread, interleaved rounds (median).

    PPO: ``n_steps = max(32, 2048 // num_envs)`` per env, one epoch of 256-sample batches. SAC: a
    gradient step per env step after ``learning_starts = sac_steps // 2``, batches of 64. The two
    VecEnvs of a pair differ in nothing else. None when stable-baselines3 is not installed.
    """
    try:
        import torch
        from stable_baselines3 import PPO, SAC
        from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

        from segway_env.sb3 import SegwaySB3VecEnv
    except ImportError:
        return None
    torch.set_num_threads(1)

    def make(kind: str, n: int) -> VecEnv:
        if kind == "DummyVecEnv":
            return DummyVecEnv([lambda: gym.make("Segway-v0") for _ in range(n)])
        return SegwaySB3VecEnv("Segway-v0", num_envs=n)

    def run(algo: str, n: int, kind: str) -> float:
        venv = make(kind, n)
        if algo == "PPO":
            model: PPO | SAC = PPO(
                "MlpPolicy", venv, n_steps=max(32, 2048 // n), batch_size=256, n_epochs=1, seed=seed, device="cpu"
            )
            steps = ppo_steps
        else:
            model = SAC("MlpPolicy", venv, learning_starts=sac_steps // 2, batch_size=64, seed=seed, device="cpu")
            steps = sac_steps
        start = time.perf_counter()
        model.learn(steps)
        return steps / (time.perf_counter() - start)

    keys = [(algo, n, kind) for algo in ("PPO", "SAC") for n in sizes for kind in VEC_ENVS]
    samples: dict[tuple[str, int, str], list[float]] = {key: [] for key in keys}
    for _ in range(rounds):
        for key in keys:
            samples[key].append(functools.partial(run, *key)())
    return TrainingResult(
        {key: statistics.median(v) for key, v in samples.items()}, {"PPO": ppo_steps, "SAC": sac_steps}, rounds
    )
