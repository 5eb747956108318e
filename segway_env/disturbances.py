"""Disturbances as configuration: pushes on the rider and a rider-mass step mid-episode.

Sensor noise, actuation delay and actuator saturation are plain constructor arguments of
:class:`segway_env.SegwayEnv`; the pieces here need a little structure of their own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["MassStep", "Push", "PushSchedule", "RandomPushes"]


@dataclass(frozen=True)
class Push:
    """A horizontal push of ``force`` N at the rider's centre of mass during ``[time, time + duration)`` s."""

    time: float
    force: float
    duration: float = 0.1

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time) and self.time >= 0.0):
            raise ValueError(f"Push.time must be finite and >= 0 s, got {self.time!r}")
        if not math.isfinite(self.force):
            raise ValueError(f"Push.force must be finite (N), got {self.force!r}")
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ValueError(f"Push.duration must be finite and > 0 s, got {self.duration!r}")


@dataclass(frozen=True)
class RandomPushes:
    """Pushes arriving as a Poisson process of ``rate`` per s, drawn from the env's ``np_random``.

    Each push has a random sign, a magnitude uniform in ``force_range`` N and lasts ``duration`` s.
    """

    rate: float = 0.2
    force_range: tuple[float, float] = (50.0, 150.0)
    duration: float = 0.1

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0.0):
            raise ValueError(f"RandomPushes.rate must be finite and > 0 per s, got {self.rate!r}")
        lo, hi = self.force_range
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
            raise ValueError(f"RandomPushes.force_range must satisfy 0 <= low <= high (N), got {self.force_range!r}")
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ValueError(f"RandomPushes.duration must be finite and > 0 s, got {self.duration!r}")

    def draw(self, rng: np.random.Generator, after: float) -> Push:
        """The next push strictly after time ``after`` (s)."""
        gap = float(rng.exponential(1.0 / self.rate))
        sign = 1.0 if rng.random() < 0.5 else -1.0
        magnitude = float(rng.uniform(*self.force_range))
        return Push(after + gap, sign * magnitude, self.duration)


class PushSchedule:
    """The pushes of one episode, queried once per control period (random ones drawn lazily).

    After :meth:`force` at ``t``, :attr:`valid_until` is the first time (s) after ``t`` at which a
    push starts or ends: the force is the same at every time in ``[t, valid_until)``, and no random
    push is drawn before it, so a caller may skip the queries in between (the vector env does)
    without changing which draws are made, or when.
    """

    def __init__(self, spec: Sequence[Push] | RandomPushes | None, rng: np.random.Generator) -> None:
        self._rng = rng
        self._random: RandomPushes | None = None
        if isinstance(spec, RandomPushes):
            self._random = spec
            self._pushes = [spec.draw(rng, 0.0)]
        else:
            self._pushes = sorted(spec or (), key=lambda p: p.time)
        #: Time (s) until which the force of the last :meth:`force` call holds (``-inf`` before the first).
        self.valid_until = -math.inf

    def force(self, t: float) -> float:
        """Total push force (N) acting at time ``t`` (s); ``t`` must not decrease between calls."""
        if self._random is not None:
            while t >= self._pushes[-1].time:
                self._pushes.append(self._random.draw(self._rng, self._pushes[-1].time))
            self._pushes = [p for p in self._pushes if p.time + p.duration > t]
        # The last random push starts after t, so a new draw can only be due at or after valid_until.
        self.valid_until = min(
            (p.time if p.time > t else p.time + p.duration for p in self._pushes if p.time + p.duration > t),
            default=math.inf,
        )
        return float(sum(p.force for p in self._pushes if p.time <= t < p.time + p.duration))


@dataclass(frozen=True)
class MassStep:
    """At ``time`` s the rider mass changes by ``delta`` kg (cargo on: > 0, off: < 0)."""

    time: float
    delta: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time) and self.time >= 0.0):
            raise ValueError(f"MassStep.time must be finite and >= 0 s, got {self.time!r}")
        if not math.isfinite(self.delta):
            raise ValueError(f"MassStep.delta must be finite (kg), got {self.delta!r}")
