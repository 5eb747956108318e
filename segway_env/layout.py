"""The compiled kernel's flat arrays, declared once by name: its constants and its per-row outputs.

A compiled function takes flat float64 arrays; their slots are named here and every user (the
kernel, the single env, the vector env, the rigid-body backends, the evaluator) indexes them by
these names. The cost terms' slots follow :data:`segway_env.cost.COST_TERMS`, so a new cost term
gets its constant (its weight) and its output column without an edit here.

- :data:`CONSTANTS`: the vector built by :func:`constants` from an :class:`~segway_env.config.EnvConfig`
  (the period, the force and fall rules, the plant's parameters except the rider mass, which
  is per row, and the cost weights).
- :data:`OUTPUTS`: what one period of a row reports: its cost-rate terms, the reward, 1.0 for a
  fall (else 0.0), the applied force (N) and the push (N).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from segway_env.config import EnvConfig
from segway_env.cost import COST_TERMS

__all__ = [
    "CONSTANTS",
    "DT",
    "FALL_ANGLE",
    "FALL_PENALTY",
    "FELL",
    "FORCE",
    "FORCE_LIMIT",
    "INERTIA",
    "LENGTH",
    "MAX_FORCE",
    "M_CART",
    "N_COST",
    "OUTPUTS",
    "PUSH",
    "REWARD",
    "SUBSTEPS",
    "TRACK_LIMIT",
    "WEIGHTS",
    "B",
    "G",
    "constants",
]

#: Slots of the constant vector, in order (``weight_<term>`` for each cost term).
CONSTANTS: tuple[str, ...] = (
    "dt",
    "substeps",
    "max_force",
    "force_limit",
    "fall_angle",
    "track_limit",
    "fall_penalty",
    "M",
    "b",
    "l",
    "I",
    "g",
    *(f"weight_{term}" for term in COST_TERMS),
)
DT = CONSTANTS.index("dt")
SUBSTEPS = CONSTANTS.index("substeps")
MAX_FORCE = CONSTANTS.index("max_force")
FORCE_LIMIT = CONSTANTS.index("force_limit")
FALL_ANGLE = CONSTANTS.index("fall_angle")
TRACK_LIMIT = CONSTANTS.index("track_limit")
FALL_PENALTY = CONSTANTS.index("fall_penalty")
M_CART = CONSTANTS.index("M")
B = CONSTANTS.index("b")
LENGTH = CONSTANTS.index("l")
INERTIA = CONSTANTS.index("I")
G = CONSTANTS.index("g")
#: Slot of the first cost weight; the weights of :data:`~segway_env.cost.COST_TERMS` follow in order.
WEIGHTS = CONSTANTS.index(f"weight_{COST_TERMS[0]}")
#: Number of cost terms (and of weights).
N_COST = len(COST_TERMS)

#: Per-row outputs of one period, in order: the cost terms, then these four.
OUTPUTS: tuple[str, ...] = (*COST_TERMS, "reward", "fell", "force", "push")
REWARD = OUTPUTS.index("reward")
FELL = OUTPUTS.index("fell")
FORCE = OUTPUTS.index("force")
PUSH = OUTPUTS.index("push")


def constants(config: EnvConfig) -> NDArray[np.float64]:
    """The constant vector of :data:`CONSTANTS` for ``config`` (float64; no saturation is ``inf``)."""
    p = config.params
    values = {
        "dt": config.dt,
        "substeps": config.substeps,
        "max_force": config.max_force,
        "force_limit": math.inf if config.force_limit is None else config.force_limit,
        "fall_angle": config.fall_angle,
        "track_limit": config.track_limit,
        "fall_penalty": config.fall_penalty,
        "M": p.M,
        "b": p.b,
        "l": p.l,
        "I": p.I,
        "g": p.g,
    }
    values.update({f"weight_{term}": getattr(config.weights, term) for term in COST_TERMS})
    return np.array([values[name] for name in CONSTANTS], dtype=np.float64)
