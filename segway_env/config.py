"""``EnvConfig``: every keyword of the Segway envs, in one frozen, validated dataclass.

:class:`~segway_env.SegwayEnv`, :class:`~segway_env.vector.SegwayVectorEnv` and the pymunk
backends take ``config=EnvConfig(...)`` or the same fields as keyword arguments
(``gym.make("Segway-v0", dt=0.005)``); :meth:`EnvConfig.build` turns either into one validated
object, so the list of keywords, their defaults and their checks live here only.

Numbers may be Python or numpy scalars (``np.float32(0.01)``, 0-d arrays); booleans are not
numbers here. Every error names the parameter, the constraint, the value and the fix.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from segway_env.cost import CostWeights
from segway_env.disturbances import MassStep, Push, RandomPushes
from segway_env.dynamics import linearize
from segway_env.params import MassRange, SegwayParams
from segway_env.references import REFERENCE_NAMES, Reference

__all__ = [
    "DEFAULT_MEASURED_NOISE",
    "MAX_POLE_DT",
    "MIN_RIDER_MASS",
    "SPEED_BOUND",
    "ConfigView",
    "EnvConfig",
    "as_number",
    "check_reference",
]

#: Default sensor noise of ``SegwayMeasured-v0``: std of the cart position (m) and tilt (rad).
DEFAULT_MEASURED_NOISE = (0.005, 0.002)
#: Largest ``p · dt`` accepted, with ``p`` the unstable pole (rad/s) of the upright plant.
#: Over one zero-order-hold period an open-loop tilt error grows by ``e^{p dt}``; at 0.4 that is
#: 1.5×, and a controller sampling slower than that acts on a state that has already run away
#: (Table 1: p = 7.6 rad/s, so dt <= 0.053 s; the registered dt = 0.01 s gives p dt = 0.076).
MAX_POLE_DT = 0.4
#: Lightest rider accepted, kg (a tenth of the chassis' M = 10 kg). The heaviest follows from the
#: plant: the unstable pole grows with the rider mass, and ``p · dt <= MAX_POLE_DT`` must hold.
MIN_RIDER_MASS = 1.0
#: Observation bounds of the velocities: |ẋ| in m/s and |θ̇| in rad/s.
SPEED_BOUND = 50.0


def as_number(name: str, value: object, hint: str = "") -> float:
    """``value`` as a float if it is a real number (Python or numpy scalar, 0-d array), not a bool."""
    v = value
    if isinstance(v, np.ndarray) and v.ndim == 0:
        v = v[()]
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number{hint}, got {value!r} ({type(value).__name__})")
    return float(v)


def _finite(name: str, value: object, low: float, strict: bool, hint: str) -> float:
    v = as_number(name, value, hint)
    if not (math.isfinite(v) and (v > low if strict else v >= low)):
        rule = f"a finite number > {low:g}" if strict else f"finite and >= {low:g}"
        raise ValueError(f"{name} must be {rule}, got {value!r}{hint}")
    return v


def _count(name: str, value: object, low: int, hint: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}{hint}, got {value!r}")
    return int(value)


def check_reference(reference: object) -> str | Reference:
    """Validate a reference spec: one of :data:`~segway_env.references.REFERENCE_NAMES` or a callable."""
    if isinstance(reference, str):
        if reference not in REFERENCE_NAMES:
            close = difflib.get_close_matches(reference, REFERENCE_NAMES, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(
                f"reference must be one of {REFERENCE_NAMES} or a Reference object, got {reference!r}{hint}"
            )
        return reference
    if not callable(reference):
        raise TypeError(f"reference must be a name or a callable t -> (r, r_dot), got {type(reference).__name__}")
    return reference  # type: ignore[return-value]


def _mass_range(value: object) -> MassRange | None:
    if value is None or isinstance(value, MassRange):
        return value
    if isinstance(value, (tuple, list)) and len(value) == 2:
        low, high = (as_number("rider_mass_range", v, " (kg)") for v in value)
        return MassRange(low, high)
    raise TypeError(
        f"rider_mass_range must be a MassRange, a (low, high) pair of numbers in kg or None, "
        f"got {value!r} ({type(value).__name__}); e.g. rider_mass_range=(60.0, 140.0)"
    )


@dataclass(frozen=True)
class EnvConfig:
    """Every constructor keyword of the Segway envs (see :class:`segway_env.SegwayEnv` for the task).

    Attributes
    ----------
    params : SegwayParams
        Physical parameters (paper Table 1); ``params.m`` is the rider mass when
        ``rider_mass_range`` is None.
    rider_mass_range : MassRange, (low, high) or None
        Per-episode rider mass range, kg (default 60–140 kg).
    observe : {"state", "measured"}
        Full state (``Segway-v0``) or the paper's noisy outputs ``y = C s + v`` (``SegwayMeasured-v0``).
    reference : str or Reference
        Default reference: ``"step"``, ``"sine"``, ``"square"``, ``"random"`` or a callable.
    dt : float
        Control period, s; ``p · dt <= MAX_POLE_DT`` with ``p`` the unstable pole.
    substeps : int
        RK4 sub-steps per control period.
    max_force : float
        Force of the action ``a = 1``, N.
    force_limit : float or None
        Actuator saturation, N (None: none beyond ``max_force``).
    weights : CostWeights
        Weights of the tracking cost.
    fall_angle : float
        Tilt beyond which the rider has fallen, rad.
    track_limit : float
        Half-length of the track, m.
    fall_penalty : float
        Reward charged once at a fall.
    initial_state_scale : float
        Half-width of the uniform initial state, SI units.
    sensor_noise_std : float, sequence or None
        Observation noise std per observed state component (None: 0 for ``state``,
        :data:`DEFAULT_MEASURED_NOISE` for ``measured``); stored as a tuple.
    actuation_delay : int
        Control periods between an action and its force.
    pushes : tuple of Push, RandomPushes or None
        Pushes on the rider.
    mass_step : MassStep or None
        A rider-mass step mid-episode.
    horizon : float
        Length over which random references are drawn, s.
    """

    params: SegwayParams = field(default_factory=SegwayParams)
    rider_mass_range: MassRange | tuple[float, float] | None = field(default_factory=MassRange)
    observe: Literal["state", "measured"] = "state"
    reference: str | Reference = "random"
    dt: float = 0.01
    substeps: int = 1
    max_force: float = 500.0
    force_limit: float | None = None
    weights: CostWeights = field(default_factory=CostWeights)
    fall_angle: float = 0.6
    track_limit: float = 5.0
    fall_penalty: float = 100.0
    initial_state_scale: float = 0.05
    sensor_noise_std: float | Sequence[float] | None = None
    actuation_delay: int = 0
    pushes: Sequence[Push] | RandomPushes | None = None
    mass_step: MassStep | None = None
    horizon: float = 10.0

    def __post_init__(self) -> None:
        put = object.__setattr__
        if self.params is None:
            put(self, "params", SegwayParams())
        if not isinstance(self.params, SegwayParams):
            raise TypeError(f"params must be a SegwayParams, got {type(self.params).__name__}")
        put(self, "rider_mass_range", _mass_range(self.rider_mass_range))
        if self.observe not in ("state", "measured"):
            raise ValueError(f"observe must be 'state' or 'measured', got {self.observe!r}")
        put(self, "reference", check_reference(self.reference))
        put(self, "dt", _finite("dt", self.dt, 0.0, True, " s"))
        pole = self.unstable_pole
        if pole * self.dt > MAX_POLE_DT:
            raise ValueError(
                f"dt={self.dt!r} s is too long for this plant: its unstable pole p = {pole:.3g} rad/s grows an "
                f"error by e^(p dt) = {math.exp(pole * self.dt):.3g}x per zero-order-hold period; need "
                f"p*dt <= {MAX_POLE_DT}, i.e. dt <= {MAX_POLE_DT / pole:.3g} s (the registered envs use 0.01 s)"
            )
        put(self, "substeps", _count("substeps", self.substeps, 1, " (RK4 steps per control period)"))
        put(self, "max_force", _finite("max_force", self.max_force, 0.0, True, " N; e.g. max_force=500.0"))
        if self.force_limit is not None:
            put(self, "force_limit", _finite("force_limit", self.force_limit, 0.0, True, " N (or None for no limit)"))
        if self.weights is None:
            put(self, "weights", CostWeights())
        if not isinstance(self.weights, CostWeights):
            raise TypeError(f"weights must be a CostWeights or None, got {type(self.weights).__name__}")
        put(self, "fall_angle", _finite("fall_angle", self.fall_angle, 0.0, True, " rad"))
        put(self, "track_limit", _finite("track_limit", self.track_limit, 0.0, True, " m"))
        put(self, "fall_penalty", _finite("fall_penalty", self.fall_penalty, 0.0, False, ""))
        put(self, "initial_state_scale", _finite("initial_state_scale", self.initial_state_scale, 0.0, False, ""))
        put(self, "sensor_noise_std", self._noise(self.sensor_noise_std))
        put(self, "actuation_delay", _count("actuation_delay", self.actuation_delay, 0, " (control periods)"))
        if self.pushes is not None and not isinstance(self.pushes, RandomPushes):
            if isinstance(self.pushes, (str, bytes)) or not isinstance(self.pushes, Sequence):
                raise TypeError(f"pushes must be a RandomPushes or a sequence of Push, got {self.pushes!r}")
            pushes = tuple(self.pushes)
            if not all(isinstance(p, Push) for p in pushes):
                raise TypeError("pushes must be a RandomPushes or a sequence of Push")
            put(self, "pushes", pushes)
        if self.mass_step is not None and not isinstance(self.mass_step, MassStep):
            raise TypeError(f"mass_step must be a MassStep or None, got {type(self.mass_step).__name__}")
        put(self, "horizon", _finite("horizon", self.horizon, 0.0, True, " s (used to draw random references)"))
        if self.mass_range is not None:
            self.check_rider_mass("rider_mass_range low", self.mass_range.low)
            self.check_rider_mass("rider_mass_range high", self.mass_range.high)

    @functools.cached_property
    def rider_mass_limits(self) -> tuple[float, float]:
        """``(MIN_RIDER_MASS, m_max)`` in kg: ``m_max`` is the heaviest rider with ``p · dt <= MAX_POLE_DT``."""
        low, high = float(self.params.m), float(self.params.m)  # the params' own rider passed the check
        while self._pole_dt(high * 2.0) <= MAX_POLE_DT and high < 1e9:
            high *= 2.0
        low, top = high, high * 2.0
        for _ in range(40):  # bisection: the pole rises monotonically with the rider mass
            mid = 0.5 * (low + top)
            low, top = (mid, top) if self._pole_dt(mid) <= MAX_POLE_DT else (low, mid)
        return MIN_RIDER_MASS, low

    def _pole_dt(self, rider_mass: float) -> float:
        a_mat, _ = linearize(self.params.with_rider_mass(rider_mass))
        return float(np.max(np.linalg.eigvals(a_mat).real)) * self.dt

    def check_rider_mass(self, name: str, mass: float) -> float:
        """``mass`` (kg) if this env resolves it, else a ``ValueError`` naming ``name`` and the valid range."""
        low, high = self.rider_mass_limits
        if not (math.isfinite(mass) and low <= mass <= high):
            raise ValueError(
                f"{name}={mass!r} kg is outside the rider masses this env resolves, [{low:g}, {high:.4g}] kg "
                f"(lightest: MIN_RIDER_MASS; heaviest: the unstable pole p must keep p*dt <= {MAX_POLE_DT} at "
                f"dt={self.dt} s); e.g. rider_mass=80.0, rider_mass_range=(60.0, 140.0)"
            )
        return mass

    def _noise(self, std: object) -> tuple[float, ...]:
        n = 4 if self.observe == "state" else 2
        if std is None:
            return (0.0,) * 4 if self.observe == "state" else DEFAULT_MEASURED_NOISE
        arr = np.asarray(std)
        if arr.dtype.kind not in "iuf":
            raise TypeError(f"sensor_noise_std must be a number or {n} numbers, got {std!r}")
        arr = np.broadcast_to(arr.astype(np.float64), (n,)) if arr.ndim == 0 else arr.astype(np.float64)
        if arr.shape != (n,):
            raise ValueError(
                f"sensor_noise_std must be a float or {n} floats for observe={self.observe!r}, got shape {arr.shape}"
            )
        if not (np.all(np.isfinite(arr)) and np.all(arr >= 0)):
            raise ValueError(f"sensor_noise_std must be finite and >= 0, got {arr.tolist()}")
        return tuple(float(v) for v in arr)

    @property
    def unstable_pole(self) -> float:
        """The unstable pole of the upright linearisation, rad/s (7.6 for Table 1)."""
        a_mat, _ = linearize(self.params)
        return float(np.max(np.linalg.eigvals(a_mat).real))

    @property
    def mass_range(self) -> MassRange | None:
        """``rider_mass_range`` as validated (a MassRange or None)."""
        return self.rider_mass_range  # type: ignore[return-value]

    @property
    def noise_std(self) -> NDArray[np.float64]:
        """``sensor_noise_std`` as a float64 array."""
        return np.asarray(self.sensor_noise_std, dtype=np.float64)

    @property
    def obs_high(self) -> NDArray[np.float32]:
        """Upper bounds of the observation (the lower ones are their negatives)."""
        state_high = np.array([2 * self.track_limit, SPEED_BOUND, math.pi, SPEED_BOUND])
        meas_high = state_high if self.observe == "state" else state_high[[0, 2]]
        return np.concatenate([meas_high, [2 * self.track_limit, SPEED_BOUND]]).astype(np.float32)

    @classmethod
    def build(cls, owner: str, config: EnvConfig | None, keywords: Mapping[str, Any]) -> EnvConfig:
        """``config`` (or the defaults) with ``keywords`` replacing fields; unknown names are a ``TypeError``."""
        if config is not None and not isinstance(config, EnvConfig):
            raise TypeError(f"config must be an EnvConfig or None, got {type(config).__name__}")
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(keywords) - set(names))
        if unknown:
            close = difflib.get_close_matches(unknown[0], names, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise TypeError(f"{owner} got unexpected keyword argument(s) {unknown}{hint}; valid keywords are {names}")
        if config is None:
            return cls(**keywords)
        return dataclasses.replace(config, **keywords) if keywords else config


class ConfigView:
    """Read-only attributes of an env's :class:`EnvConfig` (``env.dt``, ``env.max_force``, ...)."""

    config: EnvConfig

    @property
    def params(self) -> SegwayParams:
        """Nominal physical parameters."""
        return self.config.params

    @property
    def rider_mass_range(self) -> MassRange | None:
        """Per-episode rider mass range, kg."""
        return self.config.mass_range

    @property
    def observe(self) -> Literal["state", "measured"]:
        """``"state"`` or ``"measured"``."""
        return self.config.observe

    @property
    def dt(self) -> float:
        """Control period, s."""
        return self.config.dt

    @property
    def substeps(self) -> int:
        """Integration sub-steps per control period."""
        return self.config.substeps

    @property
    def max_force(self) -> float:
        """Force of the action 1, N."""
        return self.config.max_force

    @property
    def force_limit(self) -> float | None:
        """Actuator saturation, N."""
        return self.config.force_limit

    @property
    def weights(self) -> CostWeights:
        """Weights of the tracking cost."""
        return self.config.weights

    @property
    def fall_angle(self) -> float:
        """Fall angle, rad."""
        return self.config.fall_angle

    @property
    def track_limit(self) -> float:
        """Half-length of the track, m."""
        return self.config.track_limit

    @property
    def fall_penalty(self) -> float:
        """Reward charged at a fall."""
        return self.config.fall_penalty

    @property
    def initial_state_scale(self) -> float:
        """Half-width of the uniform initial state."""
        return self.config.initial_state_scale

    @property
    def sensor_noise_std(self) -> NDArray[np.float64]:
        """Observation noise std per observed state component (float64 array)."""
        return self.config.noise_std

    @property
    def actuation_delay(self) -> int:
        """Control periods between an action and its force."""
        return self.config.actuation_delay

    @property
    def pushes(self) -> tuple[Push, ...] | RandomPushes | None:
        """Pushes on the rider."""
        return self.config.pushes  # type: ignore[return-value]

    @property
    def mass_step(self) -> MassStep | None:
        """Rider-mass step mid-episode."""
        return self.config.mass_step

    @property
    def horizon(self) -> float:
        """Length of random references, s."""
        return self.config.horizon
