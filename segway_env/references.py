"""Cart-position reference signals ``r(t)`` (m) and their rates ``ṙ(t)`` (m/s).

Every reference is a frozen, picklable dataclass and a deterministic function of time; random
ones are drawn once from a seeded generator (:meth:`MixtureReference.sample`) and are then fixed.
Calling a reference with a float returns two floats, with an array of times two arrays.
Steps and pulses are ideal: their rate is 0 away from the jump and the jump itself carries no rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from segway_env.trig import sincos

__all__ = [
    "REFERENCE_NAMES",
    "MixtureDistribution",
    "MixtureReference",
    "Reference",
    "ShiftedReference",
    "SineReference",
    "SquareReference",
    "StepReference",
    "draw_mixture",
    "make_reference",
    "mixture_columns",
    "mixture_row",
    "mixture_value",
]

FloatArray = NDArray[np.float64]
#: A time in s, or an array of times.
TimeLike = float | FloatArray


@runtime_checkable
class Reference(Protocol):
    """A cart-position reference: ``r, r_dot = reference(t)`` with ``t`` in s."""

    def __call__(self, t: TimeLike) -> tuple[Any, Any]: ...


def _finite(name: str, value: float) -> None:
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")


def _positive(name: str, value: float) -> None:
    _finite(name, value)
    if value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")


def _out(t: TimeLike, r: FloatArray, rdot: FloatArray) -> tuple[Any, Any]:
    if np.ndim(t) == 0:
        return float(r), float(rdot)
    return r, rdot


@dataclass(frozen=True)
class StepReference:
    """``r(t) = amplitude`` for ``t >= time``, else 0 (paper Figs. 7–8: a 1 m step at t = 0)."""

    amplitude: float = 1.0
    time: float = 0.0

    def __post_init__(self) -> None:
        _finite("StepReference.amplitude", self.amplitude)
        _finite("StepReference.time", self.time)

    def __call__(self, t: TimeLike) -> tuple[Any, Any]:
        ta = np.asarray(t, dtype=np.float64)
        r = np.where(ta >= self.time, self.amplitude, 0.0)
        return _out(t, r, np.zeros_like(ta))


@dataclass(frozen=True)
class SineReference:
    """``r(t) = offset + amplitude · sin(omega t + phase)``; ``omega`` in rad/s (paper Fig. 15)."""

    amplitude: float = 1.0
    omega: float = 1.0
    phase: float = 0.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        _finite("SineReference.amplitude", self.amplitude)
        _positive("SineReference.omega", self.omega)
        _finite("SineReference.phase", self.phase)
        _finite("SineReference.offset", self.offset)

    def __call__(self, t: TimeLike) -> tuple[Any, Any]:
        ta = np.asarray(t, dtype=np.float64)
        arg = self.omega * ta + self.phase
        r = self.offset + self.amplitude * np.sin(arg)
        return _out(t, r, self.amplitude * self.omega * np.cos(arg))


@dataclass(frozen=True)
class SquareReference:
    """Pulse train (the paper's "pulses"): ``amplitude`` during the first ``duty`` of each period, else 0."""

    amplitude: float = 1.0
    period: float = 8.0
    duty: float = 0.5

    def __post_init__(self) -> None:
        _finite("SquareReference.amplitude", self.amplitude)
        _positive("SquareReference.period", self.period)
        if not 0.0 < self.duty < 1.0:
            raise ValueError(f"SquareReference.duty must lie in (0, 1), got {self.duty!r}")

    def __call__(self, t: TimeLike) -> tuple[Any, Any]:
        ta = np.asarray(t, dtype=np.float64)
        phase = np.mod(ta, self.period) / self.period
        r = np.where((ta >= 0.0) & (phase < self.duty), self.amplitude, 0.0)
        return _out(t, r, np.zeros_like(ta))


@dataclass(frozen=True)
class ShiftedReference:
    """``r(t) = base(t) + offset`` (m), ``ṙ(t) = base``'s rate: a reference moved along the track.

    >>> ShiftedReference(StepReference(1.0, 2.0), -0.5)(3.0)
    (0.5, 0.0)
    """

    base: Reference
    offset: float

    def __post_init__(self) -> None:
        if not callable(self.base):
            raise TypeError(f"ShiftedReference.base must be a reference r, r_dot = base(t), got {self.base!r}")
        _finite("ShiftedReference.offset", self.offset)

    def __call__(self, t: TimeLike) -> tuple[Any, Any]:
        r, rdot = self.base(t)
        return _out(t, np.asarray(r, dtype=np.float64) + self.offset, np.asarray(rdot, dtype=np.float64))


@dataclass(frozen=True)
class MixtureReference:
    """Piecewise reference for training: segments that each hold a level or a sinusoid.

    Segment ``i`` covers ``[starts[i], starts[i+1])`` (the last one runs forever) and gives
    ``levels[i] + amplitudes[i] · sin(omegas[i] (t − starts[i]))``. Build one with :meth:`sample`.
    """

    starts: tuple[float, ...]
    levels: tuple[float, ...]
    amplitudes: tuple[float, ...]
    omegas: tuple[float, ...]
    _starts: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = len(self.starts)
        if n == 0 or not (len(self.levels) == len(self.amplitudes) == len(self.omegas) == n):
            raise ValueError("MixtureReference needs equally long, non-empty starts, levels, amplitudes and omegas")
        if self.starts[0] != 0.0 or any(b <= a for a, b in zip(self.starts, self.starts[1:], strict=False)):
            raise ValueError(f"MixtureReference.starts must begin at 0 and increase, got {self.starts}")
        for name in ("levels", "amplitudes", "omegas"):
            for v in getattr(self, name):
                _finite(f"MixtureReference.{name}", v)
        object.__setattr__(self, "_starts", np.asarray(self.starts, dtype=np.float64))

    @classmethod
    def sample(cls, rng: np.random.Generator, horizon: float = 10.0, **distribution: Any) -> MixtureReference:
        """Draw a mixture over ``[0, horizon]`` s from ``rng`` (:func:`draw_mixture`).

        ``distribution``: the fields of :class:`MixtureDistribution`.
        """
        mix, counts = draw_mixture(rng, horizon, **distribution)
        return cls.from_array(mix[0], int(counts[0]))

    @classmethod
    def from_array(cls, mix: FloatArray, count: int) -> MixtureReference:
        """The mixture of the first ``count`` columns of ``mix = [starts, levels, amplitudes, omegas]`` (4, S)."""
        starts, levels, amps, omegas = (tuple(float(v) for v in row[:count]) for row in mix)
        return cls(starts, levels, amps, omegas)

    def as_array(self) -> FloatArray:
        """``[starts, levels, amplitudes, omegas]`` as a (4, S) float64 array (the compiled kernel's form)."""
        return np.array([self.starts, self.levels, self.amplitudes, self.omegas], dtype=np.float64)

    def __call__(self, t: TimeLike) -> tuple[Any, Any]:
        ta = np.asarray(t, dtype=np.float64)
        i = np.clip(np.searchsorted(self._starts, ta, side="right") - 1, 0, len(self.starts) - 1)
        level = np.asarray(self.levels)[i]
        amp = np.asarray(self.amplitudes)[i]
        omega = np.asarray(self.omegas)[i]
        r, rd = mixture_value(level, amp, omega, ta - self._starts[i])
        return _out(t, r, rd)


def mixture_value(level: Any, amplitude: Any, omega: Any, tau: Any) -> tuple[Any, Any]:
    """``r`` (m) and ``ṙ`` (m/s) of one :class:`MixtureReference` segment, ``tau`` s after its start.

    ``r = level + amplitude · sin(omega tau)``, ``ṙ = amplitude · omega · cos(omega tau)``; floats
    or arrays (the compiled kernel evaluates random references with this very function).
    """
    sin, cos = sincos(omega * tau)
    return level + amplitude * sin, amplitude * omega * cos


@dataclass(frozen=True)
class MixtureDistribution:
    """How a random reference (:class:`MixtureReference`) is drawn.

    Levels are uniform in ±``max_level`` m; a segment is a sinusoid with probability
    ``sine_probability``, with amplitude uniform in ``[0, max_amplitude]`` m and ``omega``
    uniform in ``omega_range`` rad/s; segment lengths are uniform in ``segment_range`` s.
    """

    max_level: float = 1.5
    max_amplitude: float = 0.75
    omega_range: tuple[float, float] = (0.2, 2.0)
    segment_range: tuple[float, float] = (2.0, 5.0)
    sine_probability: float = 0.5

    def __post_init__(self) -> None:
        lo, hi = self.segment_range
        if not 0 < lo <= hi:
            raise ValueError(f"segment_range must satisfy 0 < low <= high, got {self.segment_range}")

    def floats(self) -> tuple[float, float, float, float, float, float, float]:
        """The arguments of :func:`mixture_row` after ``horizon``, in its order."""
        (omega_low, omega_high), (segment_low, segment_high) = self.omega_range, self.segment_range
        return (
            self.max_level, self.max_amplitude, omega_low, omega_high, segment_low, segment_high, self.sine_probability
        )  # fmt: skip


def draw_mixture(
    rng: np.random.Generator, horizon: float = 10.0, **distribution: Any
) -> tuple[FloatArray, NDArray[np.int64]]:
    """One mixture drawn segment by segment (level, coin flip, amplitude if a sine, omega, length).

    The order of the single env since v0, so a seeded episode keeps its reference. Returns
    ``mix`` of shape ``(1, 4, S + 1)`` and ``counts`` of shape ``(1,)``, as
    :func:`segway_env.mixture_batches.sample_mixtures` with ``k = 1``.
    """
    _positive("horizon", horizon)
    d = MixtureDistribution(**distribution)
    lo, hi = d.segment_range
    cols = mixture_columns(horizon, d.segment_range)
    one = np.zeros((1, 4, cols + 1))  # one spare column against rounding of the accumulated starts
    j, start = 0, 0.0
    while True:
        one[0, :, j] = start, float(rng.uniform(-d.max_level, d.max_level)), 0.0, 0.0
        if rng.random() < d.sine_probability:
            one[0, 2, j] = float(rng.uniform(0.0, d.max_amplitude))
        one[0, 3, j] = float(rng.uniform(*d.omega_range))
        start = start + float(rng.uniform(lo, hi))
        if start >= horizon:
            return one, np.array([j + 1], dtype=np.int64)
        j += 1


def mixture_columns(horizon: float, segment_range: tuple[float, float] = (2.0, 5.0)) -> int:
    """Columns ``S`` of a batch of :func:`segway_env.mixture_batches.sample_mixtures`: enough segments for any draw over ``horizon`` s."""
    return max(1, math.ceil(horizon / segment_range[0]))


def mixture_row(
    u: Any, base: int, stride: int, cols: int, horizon: float, max_level: float, max_amplitude: float,
    omega_low: float, omega_high: float, segment_low: float, segment_high: float, sine_probability: float,
    mix: Any, i: int,
) -> int:  # fmt: skip
    """Write one mixture of a batch into ``mix[i]`` (4, >= cols) from uniform numbers; return its segment count.

    ``u[base + b * stride + c]`` is column ``c`` of block ``b``: levels, coin flips, amplitudes,
    omegas, lengths (:class:`MixtureDistribution`'s ranges, ``low + (high - low) * u`` being
    ``Generator.uniform``'s own arithmetic). Starts accumulate the lengths from 0; the count is the
    number of starts before ``horizon``. Plain loops and arithmetic: the compiled kernel installs
    episode starts with this very function.
    """
    start = 0.0
    count = 0
    for c in range(cols):
        mix[i, 0, c] = start
        mix[i, 1, c] = -max_level + (max_level - -max_level) * u[base + c]
        sine = u[base + stride + c] < sine_probability
        mix[i, 2, c] = 0.0 + (max_amplitude - 0.0) * u[base + 2 * stride + c] if sine else 0.0
        mix[i, 3, c] = omega_low + (omega_high - omega_low) * u[base + 3 * stride + c]
        if start < horizon:
            count += 1
        start = start + (segment_low + (segment_high - segment_low) * u[base + 4 * stride + c])
    return count


REFERENCE_NAMES = ("step", "sine", "square", "random")


def make_reference(spec: str | Reference, rng: np.random.Generator, horizon: float = 10.0) -> Reference:
    """Build the reference named ``spec`` (one of :data:`REFERENCE_NAMES`), or return a reference object.

    ``"random"`` draws a :class:`MixtureReference` over ``horizon`` s from ``rng``; the named
    deterministic ones use their defaults (1 m step at t = 0, 1 m sine at 1 rad/s, 1 m pulses of 8 s).
    """
    if isinstance(spec, str):
        if spec == "step":
            return StepReference()
        if spec == "sine":
            return SineReference()
        if spec == "square":
            return SquareReference()
        if spec == "random":
            return MixtureReference.sample(rng, horizon=horizon)
        raise ValueError(f"reference must be one of {REFERENCE_NAMES} or a Reference object, got {spec!r}")
    if not callable(spec):
        raise TypeError(
            f"reference must be one of {REFERENCE_NAMES} or a callable t -> (r, r_dot), got {type(spec).__name__}"
        )
    return spec
