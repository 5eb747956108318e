"""The quadratic tracking cost: the env's reward and the evaluator's ``J`` share these weights.

Per unit time the cost is

.. math::

    c = q_x (x - r)^2 + q_v (\\dot x - \\dot r)^2 + q_\\theta \\theta^2 + q_\\omega \\dot\\theta^2
        + \\rho\\, a^2, \\qquad a = F / F_{max},

and the reward of one control period is ``−c · dt``. An LQR designed with
``Q = diag(q_x, q_v, q_θ, q_ω)`` and ``R = ρ / F_max²`` (force in N) is optimal for this cost in the
linear regime, which is why :class:`baselines.LQRAgent` uses exactly these weights.

The terms are written once, in :func:`cost_rates`; the weights' field names are the terms'
names (:data:`COST_TERMS`), and every layout that carries the terms (the kernel's outputs,
``info["cost"]``, the evaluator's records) is built from that tuple. numpy calls
:func:`cost_rates` on arrays, the compiled kernel on floats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["COST_TERMS", "CostWeights", "cost_rates", "period_reward"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class CostWeights:
    """Weights of the tracking cost.

    Attributes
    ----------
    position : float
        ``q_x`` on the position error ``x − r``, 1/(m²·s).
    velocity : float
        ``q_v`` on the velocity error ``ẋ − ṙ``, s/m².
    tilt : float
        ``q_θ`` on the tilt ``θ``, 1/(rad²·s).
    tilt_rate : float
        ``q_ω`` on the tilt rate ``θ̇``, s/rad².
    effort : float
        ``ρ`` on the normalised force ``F / max_force``, 1/s.

    The defaults keep the LQR's peak force near half of a 500 N limit on a 1 m step.
    """

    position: float = 1.0
    velocity: float = 0.1
    tilt: float = 1.0
    tilt_rate: float = 0.1
    effort: float = 4.0

    def __post_init__(self) -> None:
        for name in COST_TERMS[:-1]:
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"CostWeights.{name} must be finite and >= 0, got {v!r}")
        if not (math.isfinite(self.effort) and self.effort > 0.0):
            raise ValueError(
                f"CostWeights.effort must be finite and > 0, got {self.effort!r}; "
                "a zero effort weight makes the LQR problem ill-posed"
            )

    @property
    def state_matrix(self) -> FloatArray:
        """``Q = diag(q_x, q_v, q_θ, q_ω)`` on the tracking error ``[x − r, ẋ − ṙ, θ, θ̇]``."""
        return np.diag([self.position, self.velocity, self.tilt, self.tilt_rate])

    def input_matrix(self, max_force: float) -> FloatArray:
        """``R = ρ / max_force²`` for the force in N, as a 1×1 matrix."""
        return np.array([[self.effort / max_force**2]])

    @property
    def vector(self) -> FloatArray:
        """The weights in the order of :data:`COST_TERMS` (the ``w`` of :func:`cost_rates`)."""
        return np.array([getattr(self, name) for name in COST_TERMS], dtype=np.float64)

    def terms(
        self, state: FloatArray, r: float | FloatArray, r_dot: float | FloatArray, action: float | FloatArray
    ) -> dict[str, FloatArray]:
        """Cost-rate terms (per s) for one state ``(4,)`` or a batch ``(n, 4)``; ``action`` = F / max_force."""
        s = np.asarray(state, dtype=np.float64)
        a = np.asarray(action, dtype=np.float64)
        return self.rate_terms(s[..., 0], s[..., 1], s[..., 2], s[..., 3], r, r_dot, a)

    def rate_terms(
        self, x: Any, x_dot: Any, theta: Any, theta_dot: Any, r: Any, r_dot: Any, action: Any
    ) -> dict[str, Any]:
        """:func:`cost_rates` from the state's components (floats or arrays), keyed by :data:`COST_TERMS`."""
        values = cost_rates(x, x_dot, theta, theta_dot, r, r_dot, action, self.vector)
        return dict(zip(COST_TERMS, values, strict=True))


#: The cost-rate terms, in order: the field names of :class:`CostWeights`.
COST_TERMS: tuple[str, ...] = tuple(f.name for f in fields(CostWeights))


def cost_rates(x: Any, x_dot: Any, theta: Any, theta_dot: Any, r: Any, r_dot: Any, a: Any, w: Any) -> tuple[Any, ...]:
    """The cost-rate terms of :data:`COST_TERMS` (per s) at one state, floats or arrays alike.

    ``a = F / max_force``; ``w`` the weights in the same order (:attr:`CostWeights.vector`).
    Squares are written ``e * e`` (exact to rounding for floats and arrays), so a float
    evaluation in the compiled kernel and an array evaluation in numpy give the same bits.
    Adding a term means a field of :class:`CostWeights` and its expression here, in the same place.
    """
    ex, ev = x - r, x_dot - r_dot
    return (
        w[0] * (ex * ex),
        w[1] * (ev * ev),
        w[2] * (theta * theta),
        w[3] * (theta_dot * theta_dot),
        w[4] * (a * a),
    )


def period_reward(rates: tuple[Any, ...], dt: Any, fell: Any, fall_penalty: Any) -> Any:
    """The reward of one control period: ``−dt ·`` the sum of ``rates`` (in order), ``− fall_penalty`` if it fell."""
    total = rates[0]
    for rate in rates[1:]:
        total = total + rate
    return -dt * total - fall_penalty * fell
