"""Aggregate statistics over seeds: interquartile mean and a stratified bootstrap interval.

Follows Agarwal et al., "Deep Reinforcement Learning at the Edge of the Statistical Precipice"
(NeurIPS 2021, the ``rliable`` library): the score matrix has one row per run (seed) and one column
per task (scenario); the interquartile mean (IQM) is the mean of the middle 50 % of all its
entries, and its interval comes from a *stratified* bootstrap, which resamples the runs with
replacement independently within every task, so each resample keeps every task.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import trim_mean

__all__ = ["BOOTSTRAP_SEED", "N_BOOTSTRAP", "iqm", "stratified_bootstrap_ci"]

#: Bootstrap resamples of a family's score matrix, and the seed they are drawn from.
N_BOOTSTRAP = 2000
BOOTSTRAP_SEED = 20_261_208


def _matrix(scores: ArrayLike) -> NDArray[np.float64]:
    x = np.asarray(scores, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.size == 0:
        raise ValueError(
            f"scores must be a non-empty (n_runs, n_tasks) matrix (or a 1-D vector of runs), got shape {x.shape}"
        )
    if not np.all(np.isfinite(x)):
        raise ValueError("scores must be finite; drop the runs that have no score before aggregating")
    return x


def iqm(scores: ArrayLike) -> float:
    """Interquartile mean of all entries: ``scipy.stats.trim_mean(scores, 0.25)`` over the flattened matrix.

    Parameters
    ----------
    scores : array_like, shape (n_runs, n_tasks) or (n_runs,)
        Normalised scores (here ``J(MRAC) / J(agent)``, dimensionless).

    Returns
    -------
    float
        The mean of the entries between the 25th and 75th percentiles (25 % cut from each end).

    Examples
    --------
    >>> iqm([1.0, 2.0, 3.0, 100.0])
    2.5
    """
    return float(trim_mean(_matrix(scores).ravel(), 0.25))


def stratified_bootstrap_ci(
    scores: ArrayLike,
    n_boot: int = N_BOOTSTRAP,
    seed: int = BOOTSTRAP_SEED,
    level: float = 0.95,
) -> tuple[float, float]:
    """Percentile interval of the IQM under a bootstrap stratified by task.

    Parameters
    ----------
    scores : array_like, shape (n_runs, n_tasks) or (n_runs,)
        Normalised scores, one row per run (seed), one column per task (scenario).
    n_boot : int
        Bootstrap resamples (>= 1).
    seed : int
        Seed of the generator the resamples are drawn from (the interval is reproducible).
    level : float
        Coverage of the interval, in (0, 1).

    Returns
    -------
    (low, high) : tuple of float
        The ``(1 - level) / 2`` and ``(1 + level) / 2`` percentiles of the resampled IQMs.

    Examples
    --------
    >>> stratified_bootstrap_ci([[2.0, 4.0]])  # one run: nothing to resample
    (3.0, 3.0)
    """
    x = _matrix(scores)
    if not (isinstance(n_boot, (int, np.integer)) and n_boot >= 1):
        raise ValueError(f"n_boot must be an integer >= 1 (bootstrap resamples), got {n_boot!r}")
    if not (0.0 < level < 1.0):
        raise ValueError(f"level must lie in (0, 1) (e.g. 0.95 for a 95 % interval), got {level!r}")
    n_runs, n_tasks = x.shape
    rng = np.random.default_rng(seed)
    rows = rng.integers(0, n_runs, size=(int(n_boot), n_runs, n_tasks))
    resampled = x[rows, np.arange(n_tasks)]  # (n_boot, n_runs, n_tasks): runs drawn within each task
    stats = trim_mean(resampled.reshape(int(n_boot), -1), 0.25, axis=1)
    lo, hi = np.percentile(stats, [50 * (1 - level), 50 * (1 + level)])
    return float(lo), float(hi)
