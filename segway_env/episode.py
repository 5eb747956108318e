"""Per-episode logic shared by :class:`~segway_env.SegwayEnv` and :class:`~segway_env.vector.SegwayVectorEnv`.

An episode is fixed at reset by four draws from the environment's generator, in this order:
the initial state, the rider mass, the reference signal and the push schedule
(:func:`start_episode`). Everything else an episode needs is a function of the step index
``k``: the time ``t_k`` (accumulated as ``t += dt``, exactly as a scalar clock would), the
reference ``r(t_k)`` and, for fixed pushes, the push force. :class:`StepTable` evaluates those
once per episode (or once per configuration) on the time grid, so the single env and every row
of the vector env read the same numbers instead of re-evaluating Python objects every step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from segway_env.disturbances import MassStep, Push, PushSchedule, RandomPushes
from segway_env.params import MassRange, SegwayParams
from segway_env.references import REFERENCE_NAMES, Reference, make_reference

__all__ = [
    "FIRST_FILL",
    "RESET_OPTIONS",
    "SPEED_BOUND",
    "Episode",
    "EpisodeConfig",
    "check_reference",
    "evaluate_reference",
    "fixed_push_table",
    "next_fill",
    "shared_time_grid",
    "start_episode",
    "time_grid",
]

FloatArray = NDArray[np.float64]

#: Observation bounds of the velocities: |ẋ| in m/s and |θ̇| in rad/s.
SPEED_BOUND = 50.0
#: The keys ``reset(options=...)`` accepts.
RESET_OPTIONS = ("rider_mass", "reference", "initial_state")


def check_reference(reference: object) -> str | Reference:
    """Validate a reference spec: one of :data:`~segway_env.references.REFERENCE_NAMES` or a callable."""
    if isinstance(reference, str):
        if reference not in REFERENCE_NAMES:
            raise ValueError(f"reference must be one of {REFERENCE_NAMES} or a Reference object, got {reference!r}")
        return reference
    if not callable(reference):
        raise TypeError(f"reference must be a name or a callable t -> (r, r_dot), got {type(reference).__name__}")
    return reference  # type: ignore[return-value]


@dataclass(frozen=True)
class EpisodeConfig:
    """The validated settings that decide how an episode starts (built by :class:`~segway_env.SegwayEnv`).

    Attributes
    ----------
    params : SegwayParams
        Nominal physical parameters; ``params.m`` is the rider mass when ``rider_mass_range`` is None.
    rider_mass_range : MassRange or None
        Range of the per-episode rider mass, kg.
    reference : str or Reference
        Default reference spec of an episode.
    initial_state_scale : float
        Half-width of the uniform initial state, SI units.
    track_limit : float
        Half-length of the track, m.
    fall_angle : float
        Tilt beyond which the rider has fallen, rad.
    horizon : float
        Length over which random references are drawn, s.
    pushes : tuple of Push, RandomPushes or None
        Pushes on the rider.
    mass_step : MassStep or None
        Rider-mass step mid-episode.
    """

    params: SegwayParams
    rider_mass_range: MassRange | None
    reference: str | Reference
    initial_state_scale: float
    track_limit: float
    fall_angle: float
    horizon: float
    pushes: tuple[Push, ...] | RandomPushes | None
    mass_step: MassStep | None


@dataclass
class Episode:
    """What :func:`start_episode` drew: the initial state, the rider mass (kg), the reference and the pushes."""

    state: FloatArray
    rider_mass: float
    reference: Reference
    push_schedule: PushSchedule


def _positive(name: str, value: object, hint: str = "") -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}{hint}")
    return float(value)


def start_episode(config: EpisodeConfig, rng: np.random.Generator, options: Mapping[str, Any] | None) -> Episode:
    """Validate ``options`` and draw a new episode from ``rng`` (state, mass, reference, pushes).

    Parameters
    ----------
    config : EpisodeConfig
        The environment's validated settings.
    rng : numpy.random.Generator
        The episode's generator (the env's ``np_random``); the draw order is fixed so that the
        same seed gives the same episode in the single and in the vector env.
    options : mapping or None
        ``reset`` options; see :data:`RESET_OPTIONS`.

    Returns
    -------
    Episode
    """
    options = dict(options or {})
    unknown = set(options) - set(RESET_OPTIONS)
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed options are {list(RESET_OPTIONS)}")
    if "initial_state" in options:
        state = np.asarray(options["initial_state"], dtype=np.float64)
        if state.shape != (4,) or not np.all(np.isfinite(state)):
            raise ValueError(
                "options['initial_state'] must be 4 finite floats [x, x_dot, theta, theta_dot], "
                f"got {options['initial_state']!r}"
            )
        if (
            abs(state[0]) > config.track_limit
            or abs(state[2]) > config.fall_angle
            or np.any(np.abs(state[[1, 3]]) > SPEED_BOUND)
        ):
            raise ValueError(
                f"options['initial_state'] = {state.tolist()} is outside the episode's domain: need |x| <= "
                f"track_limit={config.track_limit} m, |theta| <= fall_angle={config.fall_angle} rad "
                f"and speeds <= {SPEED_BOUND}"
            )
        state = state.copy()
    else:
        state = rng.uniform(-config.initial_state_scale, config.initial_state_scale, size=4)
    if "rider_mass" in options:
        mass = _positive("options['rider_mass']", options["rider_mass"], " kg")
    elif config.rider_mass_range is not None:
        mass = float(rng.uniform(config.rider_mass_range.low, config.rider_mass_range.high))
    else:
        mass = config.params.m
    spec = check_reference(options.get("reference", config.reference))
    reference = make_reference(spec, rng, horizon=config.horizon)
    if config.mass_step is not None and mass + config.mass_step.delta <= 0:
        raise ValueError(
            f"mass_step.delta={config.mass_step.delta} kg would make the rider mass "
            f"{mass + config.mass_step.delta} kg <= 0; use a smaller cargo change"
        )
    return Episode(state, mass, reference, PushSchedule(config.pushes, rng))


def time_grid(dt: float, n_steps: int) -> FloatArray:
    """Times ``t_0 .. t_{n_steps}`` in s with ``t_0 = 0`` and ``t_{k+1} = t_k + dt`` (float64 accumulation).

    Accumulating (rather than ``k · dt``) reproduces a clock that adds ``dt`` each step bit for bit.
    """
    times = np.empty(n_steps + 1)
    t = 0.0
    for k in range(n_steps + 1):
        times[k] = t
        t += dt
    return times


def evaluate_reference(reference: Reference, times: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``r(t)`` (m) and ``ṙ(t)`` (m/s) of ``reference`` on ``times`` (s), as two float64 arrays.

    A reference that does not accept an array of times (the protocol allows it, user callables may
    not) is evaluated one float at a time.
    """
    try:
        r, r_dot = reference(times)
        r_arr = np.asarray(r, dtype=np.float64)
        rd_arr = np.asarray(r_dot, dtype=np.float64)
        if r_arr.shape == times.shape and rd_arr.shape == times.shape:
            return r_arr, rd_arr
    except (TypeError, ValueError):
        pass
    pairs = [reference(float(t)) for t in times]
    return (
        np.fromiter((float(p[0]) for p in pairs), dtype=np.float64, count=len(pairs)),
        np.fromiter((float(p[1]) for p in pairs), dtype=np.float64, count=len(pairs)),
    )


def fixed_push_table(pushes: Sequence[Push], times: FloatArray) -> FloatArray:
    """Push force (N) at each of ``times`` (s) for a fixed list of pushes (no random draws)."""
    schedule = PushSchedule(tuple(pushes), np.random.default_rng(0))
    return np.fromiter((schedule.force(float(t)) for t in times), dtype=np.float64, count=len(times))


#: Steps of the reference table filled at reset; the second fill covers the rest of the grid.
FIRST_FILL = 64


def next_fill(filled: int, needed: int, capacity: int) -> int:
    """How far to fill a lazily evaluated per-episode table so that index ``needed`` is covered.

    The first fill covers :data:`FIRST_FILL` steps, which keeps short episodes (a fall after a
    few dozen steps) cheap; the second covers the rest of the grid, so a long episode costs two
    evaluations of its reference.
    """
    return min(capacity, max(needed + 1, FIRST_FILL if filled == 0 else capacity))


_TIME_GRIDS: dict[tuple[float, int], FloatArray] = {}


def shared_time_grid(dt: float, n_steps: int) -> FloatArray:
    """A read-only, cached :func:`time_grid` (many envs with one ``dt`` share it)."""
    key = (dt, n_steps)
    grid = _TIME_GRIDS.get(key)
    if grid is None:
        grid = time_grid(dt, n_steps)
        grid.setflags(write=False)
        if len(_TIME_GRIDS) > 32:
            _TIME_GRIDS.clear()
        _TIME_GRIDS[key] = grid
    return grid
