"""The training curve of a run: episode returns from the Monitor files and the evaluator's scores."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from eval.atomic import atomic_path

__all__ = ["monitor_returns", "plot_training_curve", "training_fall_rate"]


def monitor_returns(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """(env steps at episode end, episode return) over the run's segments ``monitor/<start_step>/``.

    Within a segment episodes are ordered by wall time and their steps counted from the segment's
    start step (a resumed run starts a new segment); episodes cut short by a resume are not logged.
    """
    steps, returns, _ = _monitor_episodes(run_dir)
    return steps, returns


def training_fall_rate(run_dir: Path, max_episode_steps: int = 1000, tail: float = 0.1) -> dict[str, float]:
    """Share of the training episodes ending in the last ``tail`` of the run's env steps that ended early.

    An episode shorter than ``max_episode_steps`` was terminated (a fall or a track exit), not
    truncated. Returns ``{"episodes", "fall_rate", "from_step"}`` (``fall_rate`` NaN without episodes).
    """
    if not 0.0 < tail <= 1.0:
        raise ValueError(f"tail must lie in (0, 1], got {tail!r}")
    steps, _, lengths = _monitor_episodes(run_dir)
    start = float(steps.max()) * (1.0 - tail) if len(steps) else 0.0
    last = lengths[steps > start]
    rate = float(np.mean(last < max_episode_steps)) if len(last) else float("nan")
    return {"episodes": len(last), "fall_rate": rate, "from_step": start}


def _monitor_episodes(run_dir: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(env steps at episode end, return, length) of every logged episode (:func:`monitor_returns`)."""
    all_steps: list[np.ndarray] = []
    all_returns: list[np.ndarray] = []
    all_lengths: list[np.ndarray] = []
    for segment in (
        sorted(p for p in (run_dir / "monitor").iterdir() if p.is_dir()) if (run_dir / "monitor").is_dir() else []
    ):
        rows: list[tuple[float, float, int]] = []
        for path in sorted(segment.glob("*.monitor.csv")):
            with path.open() as fh:
                next(fh, None)  # the JSON header line of SB3's Monitor
                rows.extend((float(r["t"]), float(r["r"]), int(r["l"])) for r in csv.DictReader(fh))
        rows.sort()
        if rows:
            all_steps.append(int(segment.name) + np.cumsum([r[2] for r in rows]).astype(float))
            all_returns.append(np.array([r[1] for r in rows]))
            all_lengths.append(np.array([r[2] for r in rows]))
    if not all_steps:
        return np.zeros(0), np.zeros(0), np.zeros(0, dtype=int)
    return np.concatenate(all_steps), np.concatenate(all_returns), np.concatenate(all_lengths)


def plot_training_curve(run_dir: Path) -> Path:
    """Write ``training_curve.png``: returns (raw and 50-episode mean) and, if logged, evaluator scores."""
    steps, returns = monitor_returns(run_dir)
    evals_path = run_dir / "evaluations.json"
    evals = json.loads(evals_path.read_text()) if evals_path.exists() else []
    fig, axes = plt.subplots(1, 2 if evals else 1, figsize=(11 if evals else 6, 4), squeeze=False)
    ax = axes[0, 0]
    if len(returns):
        ax.plot(steps, returns, ".", ms=2, alpha=0.3, color="tab:blue", label="episode return")
        k = min(50, len(returns))
        smooth = np.convolve(returns, np.ones(k) / k, mode="valid")
        ax.plot(steps[k - 1 :], smooth, color="tab:blue", label=f"{k}-episode mean")
        if returns.max() <= 0.0:  # a cost-only reward (-v0, -v1): clip the falls' outliers
            ax.set_ylim(max(returns.min(), -250), returns.max() + 5)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode return")
    ax.set_title(f"training returns: {run_dir.name}")
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    if evals:
        ax = axes[0, 1]
        ax.plot([e["timesteps"] for e in evals], [e["score"] for e in evals], "o-", color="tab:green")
        ax.axhline(1.0, color="grey", ls="--", label="MRAC = 1")
        ax.set_xlabel("environment steps")
        ax.set_ylabel("evaluator score J(MRAC)/J(agent)")
        ax.set_title("shared-evaluator score during training")
        ax.legend()
        ax.grid(alpha=0.3)
    fig.tight_layout()
    target = run_dir / "training_curve.png"
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return target
