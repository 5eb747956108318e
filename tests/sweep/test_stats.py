"""sweep.stats: IQM and the stratified bootstrap against direct (loop) computations."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

import sweep.stats
from sweep.stats import iqm, stratified_bootstrap_ci


def test_docstring_examples() -> None:
    result = doctest.testmod(sweep.stats)
    assert result.attempted > 0 and result.failed == 0


def test_iqm_is_the_mean_of_the_middle_half() -> None:
    rng = np.random.default_rng(3)
    x = rng.normal(size=(8, 5))  # 40 entries: the middle 20 after sorting
    flat = np.sort(x.ravel())
    assert iqm(x) == pytest.approx(flat[10:30].mean())
    # robust to one outlier, unlike the mean
    y = x.copy()
    y[0, 0] = 1e6
    assert abs(iqm(y) - iqm(x)) < 0.2 and y.mean() > 1e4


def _loop_bootstrap(x: np.ndarray, n_boot: int, seed: int) -> np.ndarray:
    """The same resamples drawn one by one: rows chosen per task column."""
    rng = np.random.default_rng(seed)
    rows = rng.integers(0, x.shape[0], size=(n_boot, x.shape[0], x.shape[1]))
    out = np.empty(n_boot)
    for b in range(n_boot):
        sample = np.column_stack([x[rows[b, :, j], j] for j in range(x.shape[1])])
        out[b] = iqm(sample)
    return out


def test_stratified_bootstrap_matches_a_loop_and_keeps_every_task() -> None:
    rng = np.random.default_rng(0)
    # three tasks on very different scales: a resample that dropped a task would shift the IQM a lot
    x = np.column_stack([rng.normal(1, 0.1, 6), rng.normal(10, 0.1, 6), rng.normal(100, 0.1, 6)])
    lo, hi = stratified_bootstrap_ci(x, n_boot=300, seed=5)
    boot = _loop_bootstrap(x, 300, 5)
    assert (lo, hi) == pytest.approx(tuple(np.percentile(boot, [2.5, 97.5])))
    assert lo <= iqm(x) <= hi
    assert hi - lo < 1.0  # only within-task noise; mixing tasks would give a spread of tens
    assert stratified_bootstrap_ci(x, n_boot=300, seed=5) == (lo, hi)  # seeded: reproducible


def test_interval_widens_with_spread_over_seeds() -> None:
    rng = np.random.default_rng(1)
    narrow = stratified_bootstrap_ci(1 + 0.01 * rng.normal(size=(10, 3)))
    wide = stratified_bootstrap_ci(1 + 0.5 * rng.normal(size=(10, 3)))
    assert narrow[1] - narrow[0] < wide[1] - wide[0]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"scores": []}, "non-empty"),
        ({"scores": [[1.0, np.nan]]}, "finite"),
        ({"scores": [[1.0]], "n_boot": 0}, "n_boot"),
        ({"scores": [[1.0]], "level": 1.5}, "level"),
    ],
)
def test_bad_input_is_a_value_error(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        stratified_bootstrap_ci(**kwargs)  # type: ignore[arg-type]
