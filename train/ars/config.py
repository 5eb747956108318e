"""The settings of an ARS run (:class:`ARSConfig`) and the objective it minimises (:func:`episode_objective`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from agents.linear_policy import check_memory
from segway_env.formulation import TrainingReferences

__all__ = ["BOARD_FAMILY_SHARES", "MIXES", "OBJECTIVES", "ARSConfig", "FloatArray", "episode_objective"]

FloatArray = NDArray[np.float64]

OBJECTIVES = ("log-J", "J")
"""``log-J``: the mean of ``ln J`` over a policy's episodes (the board's geometric-mean scale); ``J``: the mean ``J``."""
MIXES = ("variants", "board")
#: ``mix="board"``: each family's share of the ten default scenarios the board had when the mix was written
#: (nominal dynamics in step, sine, square, mass-sweep and tilt; one scenario each for the others; the later
#: ``tilt-edge`` and ``heavy-step`` are not in it); a family's variants split its share.
BOARD_FAMILY_SHARES = {"nominal": 5.0, "push": 1.0, "noise": 1.0, "delay": 1.0, "saturation": 1.0, "mass-step": 1.0}


def episode_objective(costs: FloatArray, objective: str) -> FloatArray:
    """Per-policy objective (lower is better) of ``costs`` shaped ``(policies, episodes)``.

    The board scores an agent by the geometric mean of ``J_c(MRAC)/J_c(agent)`` over conditions, so on
    shared episodes minimising the mean of ``ln J`` is minimising ``−ln`` of that score up to a constant
    that no policy can change. The plain mean ``J`` lets the few most expensive episodes (falls, large
    tilts under a force limit) decide, and rewards a policy that is worse on most episodes.
    """
    if objective == "log-J":
        return np.asarray(np.log(np.maximum(costs, 1e-12)).mean(axis=1), dtype=np.float64)
    if objective == "J":
        return np.asarray(costs.mean(axis=1), dtype=np.float64)
    raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")


@dataclass(frozen=True)
class ARSConfig:
    """Search settings: ``n_delta`` directions, the ``n_top`` best kept, step ``learning_rate``, noise ``delta_std``.

    ``anneal``: both the step and the noise shrink geometrically from their values at the first
    iteration to ``anneal`` times them at the last (1.0: constant, as in Mania et al.).
    ``mix``: how episodes draw a disturbance family: ``"variants"``, each variant of
    :func:`segway_env.randomisation.family_variants` alike (as ``Segway-v1(randomise=True)``);
    ``"board"``, each family with :data:`BOARD_FAMILY_SHARES`. ``sine_omega``: the frequency range
    (rad/s) of training sines (:class:`segway_env.formulation.TrainingReferences`).
    ``position_feedback=False`` holds the weights on the absolute position at zero
    (:func:`agents.linear_policy.position_entries`), so a held reference is reached without
    steady-state error.
    """

    iterations: int = 60
    n_delta: int = 8
    n_top: int = 4
    learning_rate: float = 0.1
    delta_std: float = 0.1
    episodes: int = 6
    validation_episodes: int = 48
    validate_every: int = 5
    observe: Literal["state", "measured"] = "state"
    history: int = 0
    filters: tuple[float, ...] = ()
    objective: str = "log-J"
    anneal: float = 1.0
    mix: str = "variants"
    sine_omega: tuple[float, float] = (0.3, 1.5)
    position_feedback: bool = True

    def __post_init__(self) -> None:
        for name in ("iterations", "n_delta", "n_top", "episodes", "validation_episodes", "validate_every"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"ARSConfig.{name} must be an integer >= 1, got {v!r}")
        if self.observe not in ("state", "measured"):
            raise ValueError(f"ARSConfig.observe must be 'state' or 'measured', got {self.observe!r}")
        check_memory(self.history, self.filters)
        if self.mix not in MIXES:
            raise ValueError(f"ARSConfig.mix must be one of {MIXES}, got {self.mix!r}")
        TrainingReferences(sine_omega=self.sine_omega)  # validates the range, naming it
        if self.objective not in OBJECTIVES:
            raise ValueError(f"ARSConfig.objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.n_top > self.n_delta:
            raise ValueError(f"ARSConfig.n_top ({self.n_top}) must be <= n_delta ({self.n_delta})")
        for name in ("learning_rate", "delta_std"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"ARSConfig.{name} must be a finite number > 0, got {v!r}")
        if not (math.isfinite(self.anneal) and 0 < self.anneal <= 1):
            raise ValueError(f"ARSConfig.anneal must lie in (0, 1] (1: no annealing), got {self.anneal!r}")

    def factor(self, iteration: int) -> float:
        """The annealing factor of ``iteration`` (1-based): 1 at the first, ``anneal`` at the last."""
        return float(self.anneal ** ((iteration - 1) / max(self.iterations - 1, 1)))
