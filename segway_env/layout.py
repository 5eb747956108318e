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
- :data:`ROW_INFO`: the vector env's per-step block, :data:`OUTPUTS` followed by the row's time,
  rider mass and reference (its ``info`` entries are rows of one fresh block per step).
- :data:`STARTS`: the vector built by :func:`start_constants`, how the vector kernel turns uniform
  numbers into episode starts (state scale, mass range, the random references' distribution).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from segway_env.config import EnvConfig
from segway_env.cost import COST_TERMS
from segway_env.references import MixtureDistribution, mixture_columns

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
    "REFERENCE",
    "REFERENCE_RATE",
    "REWARD",
    "RIDER_MASS",
    "ROW_INFO",
    "STARTS",
    "SUBSTEPS",
    "TIME",
    "TRACK_LIMIT",
    "WEIGHTS",
    "B",
    "G",
    "constants",
    "start_constants",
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

#: The vector env's per-step block: the outputs, then the row's ``info`` entries of these names.
ROW_INFO: tuple[str, ...] = (*OUTPUTS, "time", "rider_mass", "reference", "reference_rate")
TIME = ROW_INFO.index("time")
RIDER_MASS = ROW_INFO.index("rider_mass")
REFERENCE = ROW_INFO.index("reference")
REFERENCE_RATE = ROW_INFO.index("reference_rate")

#: Slots of the episode-start vector (:func:`start_constants`), in order: the state's half-width,
#: whether masses are drawn (1.0) and their range, the reference horizon and
#: :class:`~segway_env.references.MixtureDistribution`'s numbers, the mixture columns.
STARTS: tuple[str, ...] = (
    "state_scale", "mass_drawn", "mass_low", "mass_high", "horizon", "max_level", "max_amplitude",
    "omega_low", "omega_high", "segment_low", "segment_high", "sine_probability", "columns",
)  # fmt: skip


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


def start_constants(config: EnvConfig) -> NDArray[np.float64]:
    """The episode-start vector of :data:`STARTS` for ``config`` (random references of the default distribution)."""
    mass_range, distribution = config.mass_range, MixtureDistribution()
    low, high = (mass_range.low, mass_range.high) if mass_range is not None else (config.params.m, config.params.m)
    values = (
        config.initial_state_scale, 0.0 if mass_range is None else 1.0, low, high, config.horizon,
        *distribution.floats(), mixture_columns(config.horizon, distribution.segment_range),
    )  # fmt: skip
    return np.array(values, dtype=np.float64)
