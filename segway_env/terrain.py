"""Ground profiles for the wheeled rigid-body Segway: flat, slopes, bumps and rough ground.

The paper's model runs on a flat, frictionless-contact track; its conclusion names rough terrain
as future work. A :class:`Terrain` describes a ground height ``y = h(x)`` (m) as the sum of a
constant grade, a row of smooth bumps and, optionally, random roughness, and turns it into a
polyline (:meth:`Terrain.profile`) that :mod:`segway_env.wheeled` builds as static pymunk
segments. Roughness is the only random part; it is drawn from the generator passed in, so a
seeded env gives the same ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["TERRAIN_NAMES", "Terrain", "make_terrain"]

FloatArray = NDArray[np.float64]


def _nonnegative(name: str, value: float, unit: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
        raise ValueError(f"Terrain.{name} must be a finite number >= 0 {unit}, got {value!r}")


def _positive(name: str, value: float, unit: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ValueError(f"Terrain.{name} must be a finite number > 0 {unit}, got {value!r}")


@dataclass(frozen=True)
class Terrain:
    """A ground profile ``h(x) = grade·x + bumps(x) + roughness(x)``, heights in m.

    Attributes
    ----------
    grade : float
        Constant slope, rise over run (``0.05`` is a 5 % climb towards +x); ``|grade| <= 0.3``.
    bump_height : float
        Height of each bump, m (``0`` for none). Bumps are raised-cosine humps.
    bump_width : float
        Base width of each bump, m.
    bump_spacing : float
        Distance between bump centres, m; the first bump is centred at ``bump_spacing / 2``.
    roughness : float
        Standard deviation of the random height, m (``0`` for none): white noise smoothed by a
        Gaussian kernel of ``correlation_length``.
    correlation_length : float
        Length scale of the roughness, m.
    resolution : float
        Length of the polyline's segments along x, m.
    extent : float
        The profile covers ``[−extent, extent]`` m; it must exceed the env's track limit.

    Examples
    --------
    >>> xs, ys = Terrain(grade=0.05).profile(np.random.default_rng(0))
    >>> float(ys[-1] - ys[0]) == 0.05 * float(xs[-1] - xs[0])
    True
    """

    grade: float = 0.0
    bump_height: float = 0.0
    bump_width: float = 0.4
    bump_spacing: float = 1.5
    roughness: float = 0.0
    correlation_length: float = 0.25
    resolution: float = 0.05
    extent: float = 8.0

    def __post_init__(self) -> None:
        if not (isinstance(self.grade, (int, float)) and math.isfinite(self.grade) and abs(self.grade) <= 0.3):
            raise ValueError(f"Terrain.grade must be finite with |grade| <= 0.3 (rise over run), got {self.grade!r}")
        _nonnegative("bump_height", self.bump_height, "m")
        _positive("bump_width", self.bump_width, "m")
        _positive("bump_spacing", self.bump_spacing, "m")
        _nonnegative("roughness", self.roughness, "m")
        _positive("correlation_length", self.correlation_length, "m")
        _positive("resolution", self.resolution, "m")
        _positive("extent", self.extent, "m")
        if self.resolution > self.extent:
            raise ValueError(f"Terrain.resolution={self.resolution!r} m must not exceed extent={self.extent!r} m")

    @property
    def is_random(self) -> bool:
        """Whether :meth:`profile` draws from its generator (roughness > 0)."""
        return self.roughness > 0.0

    def deterministic_height(self, x: FloatArray) -> FloatArray:
        """Grade plus bumps at ``x`` (m), without the random roughness, m."""
        x = np.asarray(x, dtype=np.float64)
        h = self.grade * x
        if self.bump_height > 0.0:
            # distance to the nearest bump centre at (k + 1/2) * spacing
            d = np.abs((x / self.bump_spacing - 0.5) - np.round(x / self.bump_spacing - 0.5)) * self.bump_spacing
            half = 0.5 * self.bump_width
            h = h + np.where(d < half, 0.5 * self.bump_height * (1.0 + np.cos(np.pi * d / half)), 0.0)
        return h

    def profile(self, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """The polyline ``(xs, ys)`` in m over ``[−extent, extent]``, shifted so ``h(0) = 0``.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of the roughness; untouched when ``roughness == 0``.
        """
        n = max(2, round(2.0 * self.extent / self.resolution) + 1)
        xs = np.linspace(-self.extent, self.extent, n)
        ys = self.deterministic_height(xs)
        if self.is_random:
            step = float(xs[1] - xs[0])
            sigma = self.correlation_length / step  # kernel width in samples
            half = math.ceil(4.0 * sigma)
            kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
            noise = rng.standard_normal(n + 2 * half)
            smooth = np.convolve(noise, kernel / np.linalg.norm(kernel), mode="valid")
            ys = ys + self.roughness * smooth
        ys = ys - float(np.interp(0.0, xs, ys))
        return xs, ys


#: Named terrains of the wheeled env (``terrain="rough"`` etc.).
_PRESETS: dict[str, Terrain] = {
    "flat": Terrain(),
    "slope": Terrain(grade=0.05),
    "bumps": Terrain(bump_height=0.04, bump_width=0.4, bump_spacing=1.5),
    "rough": Terrain(bump_height=0.04, bump_width=0.4, bump_spacing=1.5, roughness=0.01, correlation_length=0.25),
}
TERRAIN_NAMES = tuple(_PRESETS)


def make_terrain(terrain: str | Terrain) -> Terrain:
    """A :class:`Terrain` from a preset name in :data:`TERRAIN_NAMES` or a ``Terrain`` itself.

    >>> make_terrain("slope").grade
    0.05
    """
    if isinstance(terrain, Terrain):
        return terrain
    if isinstance(terrain, str):
        if terrain not in _PRESETS:
            raise ValueError(f"terrain must be one of {TERRAIN_NAMES} or a Terrain, got {terrain!r}")
        return _PRESETS[terrain]
    raise TypeError(f"terrain must be a name in {TERRAIN_NAMES} or a Terrain, got {type(terrain).__name__}")
