"""What every measurement of :mod:`benchmarks` shares: argument checks, interleaved rounds, the LQR policy."""

from __future__ import annotations

import statistics
from collections.abc import Callable, Mapping

import control
import numpy as np
from numpy.typing import NDArray

from segway_env import CostWeights
from segway_env.dynamics import linearize

__all__ = ["check_positive_int", "lqr_gain", "median_of_rounds", "samples_of_rounds"]


def check_positive_int(name: str, value: int) -> int:
    """``value`` if it is an integer >= 1 (not a bool), else a ``ValueError`` naming ``name``."""
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return value


def samples_of_rounds(
    rounds: int, contenders: Mapping[str, Callable[[], float]], *, rotate: bool = False
) -> dict[str, list[float]]:
    """Run each contender once per round, interleaved; return each one's results, round by round.

    ``rotate``: round ``r`` starts with contender ``r mod k`` (so none always runs after the same one).
    """
    samples: dict[str, list[float]] = {name: [] for name in contenders}
    names = list(contenders)
    for r in range(rounds):
        shift = r % len(names) if rotate else 0
        for name in names[shift:] + names[:shift]:
            samples[name].append(contenders[name]())
    return samples


def median_of_rounds(
    rounds: int, contenders: Mapping[str, Callable[[], float]], *, rotate: bool = False
) -> dict[str, float]:
    """Run each contender once per round, interleaved (``rotate``: as :func:`samples_of_rounds`); return the
    median of each one's results."""
    samples = samples_of_rounds(rounds, contenders, rotate=rotate)
    return {name: statistics.median(values) for name, values in samples.items()}


def lqr_gain() -> NDArray[np.float64]:
    """LQR gain on the normalised action for the env's own cost weights (nominal 100 kg rider).

    ``a = −K [x − r, ẋ − ṙ, θ, θ̇]``: a stabilising policy, so that episodes last their full
    1000 steps and a benchmark measures stepping rather than resets.
    """
    weights = CostWeights()
    a_mat, b_mat = linearize()
    max_force = 500.0
    gain, _, _ = control.lqr(a_mat, b_mat, weights.state_matrix, weights.input_matrix(max_force))
    # K acts on the force in N; the action is F / max_force
    result: NDArray[np.float64] = np.asarray(gain, dtype=np.float64)[0] / max_force
    return result
