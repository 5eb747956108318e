"""Batches of random reference mixtures, drawn with the compiled row builder.

:func:`sample_mixtures` draws ``k`` mixtures of :class:`segway_env.references.MixtureDistribution`
from one generator; for ``k > 1`` every row is :func:`segway_env.references.mixture_row`, compiled
(:func:`segway_env.kernel_rows.fill_mixtures`), the very function the vector env's step uses to
start its episodes. It sits apart from :mod:`segway_env.references` because the compiled kernel
imports that module.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from segway_env.kernel_rows import fill_mixtures
from segway_env.references import MixtureDistribution, _positive, draw_mixture, mixture_columns

__all__ = ["mixtures_from_uniform", "sample_mixtures"]

FloatArray = NDArray[np.float64]


def sample_mixtures(
    rng: np.random.Generator, k: int, horizon: float = 10.0, **distribution: Any
) -> tuple[FloatArray, NDArray[np.int64]]:
    """Draw ``k`` mixtures in one batch from ``rng``: every draw comes from ``rng``.

    ``distribution``: the fields of :class:`MixtureDistribution` (its defaults otherwise).

    Returns ``mix`` of shape ``(k, 4, S)`` (rows ``starts, levels, amplitudes, omegas``, with
    ``S = ceil(horizon / segment_range[0])`` columns, enough for any draw) and ``counts`` (k,):
    the segments each mixture uses. Draw order: for ``k = 1``, segment by segment (level, coin
    flip, amplitude if a sine, omega, length), the order of the single env since v0, so a seeded
    episode keeps its reference; for ``k > 1``, levels, coin flips, amplitudes, omegas and lengths
    each as one ``(k, S)`` array (one call per quantity instead of five per segment and row).
    """
    if k == 1:
        return draw_mixture(rng, horizon, **distribution)
    _positive("horizon", horizon)
    d = MixtureDistribution(**distribution)
    cols = mixture_columns(horizon, d.segment_range)
    u = rng.random(size=(5, k, cols))  # one call for the five blocks: see mixtures_from_uniform
    return mixtures_from_uniform(u, horizon, **distribution)


def mixtures_from_uniform(
    u: FloatArray, horizon: float = 10.0, **distribution: Any
) -> tuple[FloatArray, NDArray[np.int64]]:
    """The batch of :func:`sample_mixtures` (``k > 1``) from its uniform numbers ``u`` of shape ``(5, k, S)``.

    ``u`` holds the blocks of levels, coin flips, amplitudes, omegas and lengths, as
    ``Generator.random`` draws them; each row is :func:`mixture_row` (compiled), so the result is
    that of five ``uniform`` / ``random`` calls of shape ``(k, S)``.
    """
    _, k, cols = u.shape
    mix = np.empty((k, 4, cols))
    counts = np.empty(k, dtype=np.int64)
    fill_mixtures(
        np.ascontiguousarray(u).reshape(-1), horizon, *MixtureDistribution(**distribution).floats(), mix, counts
    )
    return mix, counts
