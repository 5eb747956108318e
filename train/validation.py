"""Checkpoint selection on validation episodes drawn from the *training* distribution, never the benchmark.

Off-policy learners on this task are not monotone, so, as SB3's ``EvalCallback`` keeps its
``best_model``, a run's checkpoints are compared on validation episodes with deterministic actions
and the best one is the run's agent. Every validation episode is reset with a seed
:data:`segway_env.randomisation.VALIDATION_SEED` ``+ i``, which no evaluator scenario (seeds 10 000–199 999)
and no training episode (child seeds ``≥ 2**40``) uses; the benchmark's scenarios play no part in
the choice, so the leaderboard's numbers are not tuned on themselves. Two suites share that seed:

- :func:`validation_return`: episodes of the agent's own env (``-v0`` ids: random references,
  rider masses 60–140 kg); a single-seed ``segway-train`` run's choice (:func:`select_checkpoint`);
- :func:`validation_suite`: the domain-randomised ``-v1`` env (``gym.make(id, randomise=True)``,
  :mod:`segway_env.randomisation`: every disturbance family, rider masses 40–160 kg, training
  references, large initial tilts); a ``train.ship`` recipe's choice (:func:`select_v1_checkpoint`),
  whose seeds are ranked by the same score.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import segway_env  # noqa: F401 - registers the ids
from agents.algorithms import algorithm_class
from agents.sb3_agent import SB3Agent
from baselines.residual import ResidualLaw
from segway_env.randomisation import VALIDATION_SEED
from train.checkpoints import list_checkpoints, statistics_of

__all__ = [
    "VALIDATION_SEED",
    "checkpoint_agent",
    "play_episodes",
    "select_checkpoint",
    "select_v1_checkpoint",
    "validation_return",
    "validation_suite",
]


def checkpoint_agent(
    zip_path: Path, algo: str, env_id: str, history: int, residual: ResidualLaw | None = None
) -> SB3Agent:
    """The agent of one checkpoint ``model_<steps>_steps.zip`` with its ``vecnormalize_<steps>_steps.pkl``.

    ``residual``: the base law of a residual run (``run.json``'s ``"residual"``), added to the policy's action.
    """
    vn_path = statistics_of(zip_path)  # a ValueError for a file not named as a checkpoint
    model = algorithm_class(algo).load(zip_path, device="cpu")
    normalizer = None
    if vn_path.is_file():
        with vn_path.open("rb") as fh:
            normalizer = pickle.load(fh)
        normalizer.training = False
        normalizer.norm_reward = False
    return SB3Agent(model, env_id, normalizer, name=zip_path.stem, history=history, residual=residual)


def play_episodes(agent: Any, envs: list[Any], obs: NDArray[Any]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Step the already reset ``envs`` (first observations ``obs``) to their ends with ``agent``, batched.

    Returns every episode's undiscounted return and whether it terminated (fell or left the track).
    """
    n = len(envs)
    totals = np.zeros(n)
    fell = np.zeros(n, dtype=bool)
    active = np.ones(n, dtype=bool)
    state, start = None, np.ones(n, dtype=bool)  # a history agent keeps its history in state
    while active.any():
        action, state = agent.predict(obs, state=state, episode_start=start, deterministic=True)
        start = np.zeros(n, dtype=bool)
        for i in np.flatnonzero(active):
            o, r, terminated, truncated, _ = envs[i].step(action[i])
            obs[i] = o
            totals[i] += float(r)
            fell[i] = bool(terminated)
            active[i] = not (terminated or truncated)
    return totals, fell


def _checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    found = list_checkpoints(run_dir)
    if not found:
        raise FileNotFoundError(f"{run_dir / 'checkpoints'} holds no checkpoint to select from")
    return found


def validation_return(agent: Any, episodes: int = 10, seed: int = VALIDATION_SEED) -> float:
    """Mean undiscounted return of ``agent`` over ``episodes`` episodes of its own env, batched."""
    envs = [gym.make(agent.env_id) for _ in range(episodes)]
    obs = np.stack([env.reset(seed=seed + i)[0] for i, env in enumerate(envs)])
    totals, _ = play_episodes(agent, envs, obs)
    return float(totals.mean())


def select_checkpoint(
    run_dir: Path, algo: str, env_id: str, history: int, episodes: int = 10
) -> tuple[Path, list[dict[str, float]]]:
    """The checkpoint of ``run_dir`` with the best validation return, and every checkpoint's return."""
    found = _checkpoints(run_dir)
    table = [
        {
            "timesteps": steps,
            "validation_return": validation_return(checkpoint_agent(path, algo, env_id, history), episodes),
        }
        for steps, path in found
    ]
    best = max(range(len(found)), key=lambda i: table[i]["validation_return"])
    return found[best][1], table


def validation_suite(agent: Any, env_id: str, episodes: int = 40, seed: int = VALIDATION_SEED) -> dict[str, Any]:
    """Mean return, fall rate and per-family mean return of ``agent`` (observing ``env_id``) on the ``-v1`` suite."""
    if not (isinstance(episodes, int) and episodes >= 1):
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    history = int(getattr(agent, "history", 0))
    envs = []
    for _ in range(episodes):
        env: Any = gym.make(env_id, randomise=True, disable_env_checker=True)
        envs.append(env)
    firsts = [env.reset(seed=seed + i) for i, env in enumerate(envs)]
    obs = np.stack([o for o, _ in firsts])
    families = [str(info["family"]) for _, info in firsts]
    totals, fell = play_episodes(agent, envs, obs)
    for env in envs:
        env.close()
    per_family = {
        f: float(np.mean([t for t, g in zip(totals, families, strict=True) if g == f])) for f in sorted(set(families))
    }
    return {
        "episodes": episodes,
        "history": history,
        "mean_return": float(totals.mean()),
        "fall_rate": float(fell.mean()),
        "per_family": per_family,
    }


def select_v1_checkpoint(
    run_dir: Path,
    algo: str,
    env_id: str,
    history: int,
    episodes: int = 40,
    first: int = 0,
    residual: ResidualLaw | None = None,
) -> tuple[Path, list[dict[str, Any]]]:
    """The checkpoint of ``run_dir`` with the best suite return among those of ``first`` steps or more.

    The last checkpoint is always scored, so ``first`` beyond it still gives one candidate; a
    residual run's checkpoints are scored with their base law (``residual``) under them.
    """
    found = _checkpoints(run_dir)
    picked = [(steps, path) for steps, path in found if steps >= first] or found[-1:]
    table = []
    for steps, path in picked:
        row = validation_suite(checkpoint_agent(path, algo, env_id, history, residual), env_id, episodes)
        table.append({"timesteps": steps, "path": str(path), **row})
    best = max(table, key=lambda r: float(r["mean_return"]))
    return Path(str(best["path"])), table
