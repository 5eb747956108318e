"""Shared pieces of the paper reproduction: the claim record, atomic figure output, one env rollout."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import segway_env  # noqa: F401 - registers the env ids
from baselines import rollout
from baselines.rollout import Episode

__all__ = ["FAST_RATE", "FIGURES", "MASSES", "ZERO", "Claim", "save", "step_env", "verdict", "write_atomic"]

FloatArray = NDArray[np.float64]

#: The figure files :func:`paper.reproduce.reproduce` writes.
FIGURES = (
    "fig04_05_open_loop_impulse.png",
    "fig07_08_lqr_step.png",
    "fig10_11_observer_estimates.png",
    "fig13_14_observer_output_error.png",
    "fig15_16_mrac_sine.png",
    "fig17_18_bode_mass.png",
    "fig19_20_step_mass.png",
)

#: Rider masses of the uncertainty figures, kg (the evaluator's sweep range).
MASSES = (40.0, 70.0, 100.0, 130.0, 160.0)
ZERO = [0.0, 0.0, 0.0, 0.0]
#: MRAC learning rate (force in N) of Figs. 15–16: fast enough to show convergence within 10 s.
FAST_RATE = 5e5


@dataclass(frozen=True)
class Claim:
    """One row of ``paper_check.md``: where in the paper, what it claims, what we get, and the verdict."""

    where: str
    claim: str
    ours: str
    verdict: str


def write_atomic(path: Path, write: Callable[[str], None]) -> None:
    """Call ``write(tmp)`` on a temporary file next to ``path``, then move it into place."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save(fig: Any, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def step_env(agent: Any, rider_mass: float, reference: str = "step", **env_kwargs: Any) -> Episode:
    env = gym.make(agent.env_id, rider_mass_range=None, **env_kwargs)
    return rollout(
        agent, env, seed=0, options={"reference": reference, "rider_mass": rider_mass, "initial_state": ZERO}
    )


def verdict(holds: bool, yes: str, no: str) -> str:
    """``yes`` if the claim holds on our numbers, else ``no``: every verdict is computed, none typed in."""
    return yes if holds else no
