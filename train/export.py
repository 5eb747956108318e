"""Shipping a trained recipe into the zoo, for SB3 and ARS runs alike.

A recipe trains one run per seed; the seeds are ranked by a validation score (never the
benchmark's) and the **median seed** is shipped to ``<zoo>/<name>/``, the others to
``<zoo>/<name>/seeds/seed<k>/`` (the leaderboard scores them beside it, :mod:`eval.seeds`). Beside
the shipped files stand

- ``seeds.json``: ``{"shipped", "seeds": {label: ...}, "mrac", "manifest"}``, every seed's record
  and board row at shipping time;
- ``evaluation.json``: the shipped agent's board row, MRAC's row, the board's manifest and wall time;
- ``training_curve.png``: every seed's validation score against env steps and against time.

The trainer-specific parts (which files a run holds, how its checkpoints are scored) stay with
the trainer: :mod:`train.ship` for SB3 runs, :mod:`train.ars.ship` for ARS runs.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from eval.atomic import atomic_path
from train.artefacts import write_json_atomic
from train.checkpoints import checkpoint_steps, statistics_of

__all__ = [
    "copy_checkpoint",
    "copy_files",
    "median_seed",
    "plot_seed_curves",
    "seed_folders",
    "write_evaluation",
    "write_seeds",
]


def median_seed(scores: dict[str, float]) -> str:
    """The run whose score is the median (the lower middle for an even count)."""
    if not scores:
        raise ValueError("median_seed needs at least one run")
    ranked = sorted(scores, key=lambda k: (scores[k], k))
    return ranked[(len(ranked) - 1) // 2]


def seed_folders(target: Path, seeds: dict[str, int], shipped: str) -> dict[str, Path]:
    """The folder of every seed (``{label: seed}``): ``target`` for ``shipped``, ``target/seeds/seed<k>`` else.

    ``target/seeds/`` is emptied first, so no seed of an earlier shipping stays behind.
    """
    target.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(target / "seeds", ignore_errors=True)
    folders = {label: target if label == shipped else target / "seeds" / f"seed{seed}" for label, seed in seeds.items()}
    for folder in folders.values():
        folder.mkdir(parents=True, exist_ok=True)
    return folders


def copy_files(source: Path, target: Path, files: Iterable[str]) -> None:
    """Copy each of ``files`` from ``source`` to ``target`` (with their times)."""
    for file in files:
        shutil.copy2(source / file, target / file)


def copy_checkpoint(checkpoint: Path, target: Path) -> int:
    """Copy ``model_<steps>_steps.zip`` (and its statistics) to ``target`` as the entry's model; returns ``steps``."""
    steps = checkpoint_steps(checkpoint)
    shutil.copy2(checkpoint, target / "model.zip")
    vn = statistics_of(checkpoint)
    if vn.is_file():
        shutil.copy2(vn, target / "vecnormalize.pkl")
    return steps


def plot_seed_curves(
    curves: dict[str, list[dict[str, Any]]],
    target: Path,
    title: str,
    ylabel: str = "validation return (-v1 suite)",
    time_label: str = "wall-clock minutes of training (one torch thread)",
) -> Path:
    """Validation score (``mean_return``) of every seed against env steps and against time (``wall_minutes``)."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for label, rows in sorted(curves.items()):
        steps = [r["timesteps"] for r in rows]
        ret = [r["mean_return"] for r in rows]
        axes[0].plot(steps, ret, "o-", ms=3, label=label)
        axes[1].plot([r["wall_minutes"] for r in rows], ret, "o-", ms=3, label=label)
    axes[0].set_xlabel("environment steps")
    axes[0].ticklabel_format(axis="x", style="sci", scilimits=(0, 0))  # 1.2e5 ..., never 120000130000
    axes[1].set_xlabel(time_label)
    for ax in axes:
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)
    return target


def write_evaluation(target: Path, row: dict[str, Any], steps: int, board: Any) -> None:
    """``target/evaluation.json``: the entry's leaderboard row, MRAC's row and the board's manifest."""
    rows = {r["agent"]: r for r in board.document["rows"]}
    write_json_atomic(
        target / "evaluation.json",
        {
            "agent": row,
            "selected_timesteps": steps,
            "mrac": rows.get("mrac"),
            "manifest": board.document["manifest"],
            "wall_seconds": board.wall_time,
        },
    )


def write_seeds(
    target: Path, name: str, shipped: str, seeds: dict[str, dict[str, Any]], board: Any, steps: int
) -> dict[str, Any]:
    """``seeds.json`` (every seed's record) and the shipped seed's ``evaluation.json``; returns ``seeds.json``.

    ``board`` scored every seed as the agent ``"<name> (<label>)"``; the shipped seed's row is
    written under the entry's own ``name``, trained to ``steps`` env steps.
    """
    rows = {row["agent"]: row for row in board.document["rows"]}
    document = {"shipped": shipped, "seeds": seeds, "mrac": rows.get("mrac"), "manifest": board.document["manifest"]}
    write_json_atomic(target / "seeds.json", document)
    write_evaluation(target, {**rows[f"{name} ({shipped})"], "agent": name}, steps, board)
    return document
