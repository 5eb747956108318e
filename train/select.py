"""Checkpoint selection on a validation set drawn from the *training* distribution.

Off-policy learners on this task are not monotone: the zoo's SAC run scored 0.65 against MRAC
at 1e5 steps during training and fell on the 1 m step at 2e5. Following SB3's ``EvalCallback``
(its ``best_model``), a run's checkpoints are compared on the env it was trained on (random
references, rider masses 60–140 kg) with deterministic actions, on validation seeds
``VALIDATION_SEED + i`` that no evaluator scenario uses (those start at 10 000 and stay below
200 000). The benchmark's scenarios play no part in the choice, so the leaderboard's numbers are
not tuned on themselves.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.sb3_agent import SB3Agent, algorithm_class
from train.cli import _CKPT

__all__ = ["VALIDATION_SEED", "checkpoint_agent", "play_episodes", "select_checkpoint", "validation_return"]

#: First validation seed; disjoint from every scenario seed of :mod:`eval.scenarios`.
VALIDATION_SEED = 1_000_000


def checkpoint_agent(zip_path: Path, algo: str, env_id: str, history: int) -> SB3Agent:
    """The agent of one checkpoint ``model_<steps>_steps.zip`` with its ``vecnormalize_<steps>_steps.pkl``."""
    steps = _CKPT.search(zip_path.name)
    if steps is None:
        raise ValueError(f"{zip_path} is not a checkpoint named model_<steps>_steps.zip")
    model = algorithm_class(algo).load(zip_path, device="cpu")
    vn_path = zip_path.with_name(f"vecnormalize_{steps.group(1)}_steps.pkl")
    normalizer = None
    if vn_path.is_file():
        with vn_path.open("rb") as fh:
            normalizer = pickle.load(fh)
        normalizer.training = False
        normalizer.norm_reward = False
    return SB3Agent(model, env_id, normalizer, name=zip_path.stem, history=history)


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


def validation_return(agent: Any, episodes: int = 10, seed: int = VALIDATION_SEED) -> float:
    """Mean undiscounted return of ``agent`` over ``episodes`` episodes of its own env, batched."""
    import gymnasium as gym

    import segway_env  # noqa: F401 - registers the ids

    envs = [gym.make(agent.env_id) for _ in range(episodes)]
    obs = np.stack([env.reset(seed=seed + i)[0] for i, env in enumerate(envs)])
    totals, _ = play_episodes(agent, envs, obs)
    return float(totals.mean())


def select_checkpoint(
    run_dir: Path, algo: str, env_id: str, history: int, episodes: int = 10
) -> tuple[Path, list[dict[str, float]]]:
    """The checkpoint of ``run_dir`` with the best validation return, and every checkpoint's return."""
    found = sorted(
        (
            (int(m.group(1)), p)
            for p in (run_dir / "checkpoints").glob("model_*_steps.zip")
            if (m := _CKPT.search(p.name))
        ),
    )
    if not found:
        raise FileNotFoundError(f"{run_dir / 'checkpoints'} holds no checkpoint to select from")
    table = [
        {
            "timesteps": steps,
            "validation_return": validation_return(checkpoint_agent(path, algo, env_id, history), episodes),
        }
        for steps, path in found
    ]
    best = max(range(len(found)), key=lambda i: table[i]["validation_return"])
    return found[best][1], table
