"""The quadratic tracking cost: the env's reward and the evaluator's ``J`` share these weights.

Per unit time the cost is

.. math::

    c = q_x (x - r)^2 + q_v (\\dot x - \\dot r)^2 + q_\\theta \\theta^2 + q_\\omega \\dot\\theta^2
        + \\rho\\, a^2, \\qquad a = F / F_{max},

and the reward of one control period is ``−c · dt``. An LQR designed with
``Q = diag(q_x, q_v, q_θ, q_ω)`` and ``R = ρ / F_max²`` (force in N) is optimal for this cost in the
linear regime, which is why :class:`baselines.LQRAgent` uses exactly these weights.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["CostWeights"]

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
        for name in ("position", "velocity", "tilt", "tilt_rate"):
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
        """The terms from the state's components, floats or arrays alike.

        Squares are written ``e * e`` (exact to rounding for floats and arrays), so a float
        evaluation in the single env and an array evaluation in the vector env give the same bits.
        """
        ex, ev = x - r, x_dot - r_dot
        return {
            "position": self.position * (ex * ex),
            "velocity": self.velocity * (ev * ev),
            "tilt": self.tilt * (theta * theta),
            "tilt_rate": self.tilt_rate * (theta_dot * theta_dot),
            "effort": self.effort * (action * action),
        }
