"""Checkpoint selection for ``-v1`` runs on a validation suite of the board's families, never the benchmark.

The suite is ``episodes`` episodes of the domain-randomised env (``gym.make(id, randomise=True)``,
:mod:`segway_env.randomisation`: every disturbance family, rider masses 40–160 kg, training
references, large initial tilts) reset with seeds :data:`segway_env.randomisation.VALIDATION_SEED`
``+ i``, which no evaluator scenario (seeds 10 000–199 999), no ``-v0`` validation
(:data:`train.select.VALIDATION_SEED` ``+ i``) and no training episode (child seeds ``≥ 2**40``)
uses. A checkpoint's score is its mean ``-v1`` return there (deterministic actions); the shipped
checkpoint is the best one, and a recipe's seeds are ranked by the same score.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from segway_env.randomisation import VALIDATION_SEED
from train.select import checkpoint_agent, play_episodes

__all__ = ["select_v1_checkpoint", "validation_suite"]


def validation_suite(agent: Any, env_id: str, episodes: int = 40, seed: int = VALIDATION_SEED) -> dict[str, Any]:
    """Mean return, fall rate and per-family mean return of ``agent`` (observing ``env_id``) on the suite."""
    import gymnasium as gym

    import segway_env  # noqa: F401 - registers the ids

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
    run_dir: Path, algo: str, env_id: str, history: int, episodes: int = 40, first: int = 0
) -> tuple[Path, list[dict[str, Any]]]:
    """The checkpoint of ``run_dir`` with the best suite return among those of ``first`` steps or more.

    The last checkpoint is always scored, so ``first`` beyond it still gives one candidate.
    """
    from train.cli import _CKPT

    found = sorted(
        (int(m.group(1)), p) for p in (run_dir / "checkpoints").glob("model_*_steps.zip") if (m := _CKPT.search(p.name))
    )
    if not found:
        raise FileNotFoundError(f"{run_dir / 'checkpoints'} holds no checkpoint to select from")
    picked = [(steps, path) for steps, path in found if steps >= first] or found[-1:]
    table = []
    for steps, path in picked:
        row = validation_suite(checkpoint_agent(path, algo, env_id, history), env_id, episodes)
        table.append({"timesteps": steps, "path": str(path), **row})
    best = max(table, key=lambda r: float(r["mean_return"]))
    return Path(str(best["path"])), table
