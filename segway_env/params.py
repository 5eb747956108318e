"""Physical parameters of the Segway-with-rider model (paper Table 1).

The rider is a rigid rod of mass ``m`` whose centre of mass sits ``l`` above the pivot on a cart
of mass ``M``; see :mod:`segway_env.dynamics` for the equations of motion.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

__all__ = ["MassRange", "SegwayParams"]


def _check_finite(owner: str, name: str, value: float) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise TypeError(f"{owner}.{name} must be a real number, got {value!r} ({type(value).__name__})")
    if not math.isfinite(value):
        raise ValueError(f"{owner}.{name} must be finite, got {value!r}; pass a finite number")


def _check_positive(owner: str, name: str, value: float) -> None:
    _check_finite(owner, name, value)
    if value <= 0.0:
        raise ValueError(f"{owner}.{name} must be > 0, got {value!r}; pass a positive value")


@dataclass(frozen=True)
class SegwayParams:
    """Parameters of the cart-and-rod Segway model, SI units, paper Table 1 defaults.

    Attributes
    ----------
    M : float
        Mass of the Segway platform (cart), kg.
    m : float
        Mass of the rider (rod), kg. Environments randomise it per episode.
    b : float
        Viscous friction coefficient of the cart, N·s/m.
    l : float
        Distance from the pivot to the rider's centre of mass, m.
    I : float
        Rider's moment of inertia about its centre of mass, kg·m².
    g : float
        Gravitational acceleration, m/s².

    Examples
    --------
    >>> p = SegwayParams()
    >>> p.M, p.m, p.l
    (10.0, 100.0, 1.7)
    >>> p.with_rider_mass(80.0).m
    80.0
    """

    M: float = 10.0
    m: float = 100.0
    b: float = 0.25
    l: float = 1.7  # noqa: E741 - the paper's symbol
    I: float = 2.5  # noqa: E741 - the paper's symbol
    g: float = 9.8

    def __post_init__(self) -> None:
        for name in ("M", "m", "l", "I", "g"):
            _check_positive("SegwayParams", name, getattr(self, name))
        _check_finite("SegwayParams", "b", self.b)
        if self.b < 0.0:
            raise ValueError(f"SegwayParams.b must be >= 0, got {self.b!r}; friction cannot add energy")

    @property
    def total_mass(self) -> float:
        """``M + m``, kg."""
        return self.M + self.m

    @property
    def pivot_inertia(self) -> float:
        """Rider's inertia about the pivot, ``I + m l²``, kg·m²."""
        return self.I + self.m * self.l**2

    @property
    def denominator(self) -> float:
        """Determinant of the upright mass matrix, ``I(M + m) + M m l²`` (paper Eq. 12), kg²·m²."""
        return self.I * self.total_mass + self.M * self.m * self.l**2

    def tilt_limit(self, max_force: float) -> float:
        """``θ_lim = atan(F / ((M + m) g))``, rad: the largest tilt from rest a force ``F`` (N) can stop.

        Beyond it ``θ̈ > 0`` whatever the controller does (:mod:`eval.plant_limits` derives it).
        """
        _check_positive("SegwayParams.tilt_limit", "max_force", max_force)
        return math.atan(max_force / (self.total_mass * self.g))

    def with_rider_mass(self, rider_mass: float) -> SegwayParams:
        """Return a copy with rider mass ``m = rider_mass`` (kg), validated."""
        return dataclasses.replace(self, m=float(rider_mass))


@dataclass(frozen=True)
class MassRange:
    """Closed interval of rider masses in kg, ``low <= high``, both > 0.

    >>> MassRange(60.0, 140.0).contains(100.0)
    True
    """

    low: float = 60.0
    high: float = 140.0

    def __post_init__(self) -> None:
        _check_positive("MassRange", "low", self.low)
        _check_positive("MassRange", "high", self.high)
        if self.low > self.high:
            raise ValueError(
                f"MassRange must have low <= high, got low={self.low!r} > high={self.high!r}; swap the two bounds"
            )

    def contains(self, mass: float) -> bool:
        """Whether ``mass`` (kg) lies in the closed interval."""
        return self.low <= mass <= self.high
