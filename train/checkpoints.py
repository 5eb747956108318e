"""The SB3 checkpoints of a run: ``checkpoints/model_<steps>_steps.zip`` beside ``vecnormalize_<steps>_steps.pkl``.

One place for the file names: ``segway-train`` writes and prunes them, :mod:`train.validation`
scores them, :mod:`train.export` copies the chosen one into the zoo. Every model file is
self-contained (:mod:`agents.bundle`: its run record and statistics inside) and written atomically.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from stable_baselines3.common.vec_env import VecNormalize

from agents.bundle import embed
from eval.atomic import atomic_path

__all__ = [
    "CHECKPOINT_NAME",
    "checkpoint_steps",
    "latest_checkpoint",
    "list_checkpoints",
    "prune_checkpoints",
    "save_checkpoint",
    "save_model",
    "statistics_of",
]

#: A checkpoint's file name; its group is the env steps it was saved at.
CHECKPOINT_NAME = re.compile(r"model_(\d+)_steps\.zip$")


def checkpoint_steps(path: Path) -> int:
    """The env steps in the name of ``path`` (``model_<steps>_steps.zip``); a ``ValueError`` for another name."""
    found = CHECKPOINT_NAME.search(path.name)
    if found is None:
        raise ValueError(f"{path} is not a checkpoint named model_<steps>_steps.zip")
    return int(found.group(1))


def statistics_of(checkpoint: Path) -> Path:
    """The ``VecNormalize`` statistics file that belongs to ``checkpoint`` (it may not exist)."""
    return checkpoint.with_name(f"vecnormalize_{checkpoint_steps(checkpoint)}_steps.pkl")


def list_checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    """Every ``(steps, path)`` of ``run_dir/checkpoints/``, oldest first."""
    return sorted(
        (int(m.group(1)), p)
        for p in (run_dir / "checkpoints").glob("model_*_steps.zip")
        if (m := CHECKPOINT_NAME.search(p.name))
    )


def latest_checkpoint(run_dir: Path) -> tuple[Path, int] | None:
    """The newest checkpoint of a run and its step count, if any."""
    found = list_checkpoints(run_dir)
    if not found:
        return None
    steps, path = found[-1]
    return path, steps


def prune_checkpoints(run_dir: Path, keep: int) -> list[int]:
    """Delete all but the ``keep`` newest checkpoints (model and statistics); 0 keeps all. Returns the steps removed."""
    if keep <= 0:
        return []
    removed = list_checkpoints(run_dir)[:-keep]
    for _, path in removed:
        path.unlink()
        statistics_of(path).unlink(missing_ok=True)
    return [steps for steps, _ in removed]


def save_model(model: Any, venv: Any, model_path: Path, vn_path: Path, record: dict[str, Any]) -> None:
    """Normalisation statistics and the self-contained model (record and statistics inside), each atomic."""
    normalized = isinstance(venv, VecNormalize)
    if normalized:
        with atomic_path(vn_path) as tmp:
            venv.save(str(tmp))
    with atomic_path(model_path) as tmp:
        with tmp.open("wb") as fh:
            model.save(fh)
        embed(tmp, {**record, "normalize": normalized}, vn_path if normalized else None)


def save_checkpoint(model: Any, run_dir: Path, record: dict[str, Any]) -> Path:
    """Save ``model`` (and its VecNormalize, and an off-policy model's replay buffer) as a checkpoint."""
    steps = int(model.num_timesteps)
    path = run_dir / "checkpoints" / f"model_{steps}_steps.zip"
    save_model(model, model.get_env(), path, statistics_of(path), record)
    if getattr(model, "replay_buffer", None) is not None:
        with atomic_path(run_dir / "checkpoints" / "replay_buffer.pkl") as tmp:
            model.save_replay_buffer(tmp)
    return path
