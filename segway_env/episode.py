"""Per-episode logic shared by :class:`~segway_env.SegwayEnv` and :class:`~segway_env.vector.SegwayVectorEnv`.

Episodes start in batches (:func:`draw_starts`): the rows being reset draw, from one generator and
in this order, their initial states (one ``(k, 4)`` draw), their rider masses (one ``(k,)``
draw), their random references (:func:`~segway_env.mixture_batches.sample_mixtures`, one batch) and
their push schedules (row by row, only for :class:`~segway_env.RandomPushes`). The single env is
the batch of one, so a vector env of one row seeded ``s`` is the single env seeded ``s``.

Everything else an episode needs is a function of the step index ``k``: the time ``t_k``
(accumulated as ``t += dt``, exactly as a scalar clock would), the reference ``r(t_k)`` (a random
mixture is evaluated by the compiled kernel; any other reference once per configuration on the
time grid, :class:`ReferenceTables`) and, for fixed pushes, the push force.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from segway_env.config import SPEED_BOUND, EnvConfig, as_number, check_reference
from segway_env.disturbances import Push, PushSchedule
from segway_env.mixture_batches import sample_mixtures
from segway_env.references import (
    MixtureReference,
    Reference,
    make_reference,
)

__all__ = [
    "FIRST_FILL",
    "RESET_OPTIONS",
    "SPEED_BOUND",
    "ReferenceTables",
    "Starts",
    "check_options",
    "draw_starts",
    "evaluate_checked",
    "evaluate_reference",
    "fixed_push_table",
    "shared_time_grid",
    "time_grid",
]

FloatArray = NDArray[np.float64]

#: The keys ``reset(options=...)`` accepts.
RESET_OPTIONS = ("rider_mass", "reference", "initial_state")


@dataclass
class Starts:
    """What :func:`draw_starts` drew for ``k`` rows.

    ``states`` (k, 4) and ``masses`` (k,) in SI units; ``mixtures`` (k, 4, S) and ``counts`` (k,)
    hold each random reference in the kernel's form (``counts[j] = 0``: row ``j`` has the
    reference ``references[j]`` instead); ``schedules`` the rows' push schedules.
    """

    states: FloatArray
    masses: FloatArray
    mixtures: FloatArray
    counts: NDArray[np.int64]
    references: list[Reference | None]
    schedules: list[PushSchedule]


def check_options(config: EnvConfig, options: Mapping[str, Any] | None) -> dict[str, Any]:
    """Validate ``reset`` options (:data:`RESET_OPTIONS`) and return them parsed."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise TypeError(f"options must be a dict or None, got {type(options).__name__}")
    unknown = set(options) - set(RESET_OPTIONS)
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed options are {list(RESET_OPTIONS)}")
    parsed: dict[str, Any] = {}
    if "initial_state" in options:
        raw = options["initial_state"]
        state = np.asarray(raw)
        if state.dtype.kind not in "iuf" or state.shape != (4,) or not np.all(np.isfinite(state)):
            raise ValueError(
                f"options['initial_state'] must be 4 finite floats [x, x_dot, theta, theta_dot], got {raw!r}"
            )
        state = state.astype(np.float64)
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
        parsed["initial_state"] = state
    if "rider_mass" in options:
        mass = as_number("options['rider_mass']", options["rider_mass"], " in kg (e.g. 80.0)")
        if not (math.isfinite(mass) and mass > 0):
            raise ValueError(f"options['rider_mass'] must be a finite number > 0, got {mass!r} kg")
        config.check_rider_mass("options['rider_mass']", mass)
        if config.mass_step is not None and mass + config.mass_step.delta <= 0:
            raise ValueError(
                f"mass_step.delta={config.mass_step.delta} kg would make the rider mass "
                f"{mass + config.mass_step.delta} kg <= 0; use a smaller cargo change"
            )
        parsed["rider_mass"] = mass
    if "reference" in options:
        parsed["reference"] = check_reference(options["reference"])
    return parsed


def draw_starts(config: EnvConfig, rng: np.random.Generator, options: Sequence[dict[str, Any]]) -> Starts:
    """Draw the episode starts of ``len(options)`` rows from ``rng`` (order: module docstring).

    ``options`` are the rows' parsed options (:func:`check_options`); a given initial state, mass
    or reference replaces that row's draw (and draws nothing).
    """
    k = len(options)
    plain = not any(options)
    scale = config.initial_state_scale
    if plain:
        states = rng.uniform(-scale, scale, size=(k, 4))
    else:
        states = np.empty((k, 4))
        drawn = [j for j in range(k) if "initial_state" not in options[j]]
        if drawn:
            states[drawn] = rng.uniform(-scale, scale, size=(len(drawn), 4))
        for j in range(k):
            if "initial_state" in options[j]:
                states[j] = options[j]["initial_state"]
    mass_range = config.mass_range
    if plain:
        masses = rng.uniform(mass_range.low, mass_range.high, size=k) if mass_range else np.full(k, config.params.m)
    else:
        masses = np.full(k, config.params.m)
        drawn = [j for j in range(k) if "rider_mass" not in options[j]]
        if drawn and mass_range is not None:
            masses[drawn] = rng.uniform(mass_range.low, mass_range.high, size=len(drawn))
        for j in range(k):
            if "rider_mass" in options[j]:
                masses[j] = options[j]["rider_mass"]
    if config.mass_step is not None and np.any(masses + config.mass_step.delta <= 0):
        raise ValueError(
            f"mass_step.delta={config.mass_step.delta} kg would make the rider mass "
            f"{masses.min() + config.mass_step.delta} kg <= 0; use a smaller cargo change or a heavier rider_mass_range"
        )
    spec = config.reference
    random = isinstance(spec, str) and spec == "random"
    if plain and not random and not isinstance(spec, MixtureReference):
        # one reference for every row: a named one draws nothing, so one object stands for k of them
        reference = make_reference(spec, rng, horizon=config.horizon)
        mixtures, counts = np.zeros((k, 4, 1)), np.zeros(k, dtype=np.int64)
        references: list[Reference | None] = [reference] * k
    elif plain and random:
        mixtures, counts = sample_mixtures(rng, k, horizon=config.horizon)
        references = [None] * k
    else:
        mixtures, counts, references = _row_references(config, rng, options)
    if config.pushes is None:
        schedules = [_NO_PUSHES] * k
    else:  # RandomPushes draw row by row (the single env's order); fixed pushes draw nothing
        schedules = [PushSchedule(config.pushes, rng) for _ in range(k)]
    return Starts(states, masses, mixtures, counts, references, schedules)


def _row_references(
    config: EnvConfig, rng: np.random.Generator, options: Sequence[dict[str, Any]]
) -> tuple[FloatArray, NDArray[np.int64], list[Reference | None]]:
    """The references of rows with their own ``reference`` options: random ones in one batch, then the others."""
    k = len(options)
    specs = [o.get("reference", config.reference) for o in options]
    random_rows = [j for j in range(k) if isinstance(specs[j], str) and specs[j] == "random"]
    drawn_mix, drawn_counts = sample_mixtures(rng, len(random_rows), horizon=config.horizon)
    width = drawn_mix.shape[2]
    references: list[Reference | None] = [None] * k
    for j in range(k):
        spec = specs[j]
        if isinstance(spec, MixtureReference):
            width = max(width, len(spec.starts))
        elif not (isinstance(spec, str) and spec == "random"):
            references[j] = make_reference(spec, rng, horizon=config.horizon)
    mixtures = np.zeros((k, 4, width))
    counts = np.zeros(k, dtype=np.int64)
    mixtures[random_rows, :, : drawn_mix.shape[2]] = drawn_mix
    counts[random_rows] = drawn_counts
    for j in range(k):
        spec = specs[j]
        if isinstance(spec, MixtureReference):
            mixtures[j, :, : len(spec.starts)] = spec.as_array()
            counts[j] = len(spec.starts)
            references[j] = None
    return mixtures, counts, references


_NO_PUSHES = PushSchedule(None, np.random.default_rng(0))


def evaluate_checked(reference: Reference, times: FloatArray, obs_bound: float) -> tuple[FloatArray, FloatArray]:
    """:func:`evaluate_reference`, refusing non-finite values and warning beyond the observation bound."""
    r, rd = evaluate_reference(reference, times)
    bad = ~(np.isfinite(r) & np.isfinite(rd))
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"reference {reference!r} returned a non-finite value at t={times[j]:g} s: r={float(r[j])!r}, "
            f"r_dot={float(rd[j])!r}; a reference must return finite (r in m, r_dot in m/s) at every time"
        )
    peak, peak_rate = float(np.max(np.abs(r))), float(np.max(np.abs(rd)))
    if peak > obs_bound or peak_rate > SPEED_BOUND:
        warnings.warn(
            f"reference {reference!r} reaches |r| = {peak:g} m / |r_dot| = {peak_rate:g} m/s, beyond the observation "
            f"bounds {obs_bound:g} m (2 x track_limit) / {SPEED_BOUND:g} m/s: the observation clips it and the "
            "cart cannot follow it on the track; use a reference within the track",
            UserWarning,
            stacklevel=4,
        )
    return r, rd


class ReferenceTables:
    """``r(t_k)``, ``ṙ(t_k)`` on the time grid of each distinct (non-mixture) reference, evaluated once.

    ``index(reference)`` gives a row of :attr:`r` / :attr:`rd` (shape ``(tables, steps + 1)``);
    equal (hashable) references share a row. :meth:`grow` extends the grid (no TimeLimit).
    """

    def __init__(self, dt: float, steps: int, obs_bound: float) -> None:
        self.dt, self.obs_bound = dt, obs_bound
        self.times = shared_time_grid(dt, steps)
        self.r = np.zeros((0, steps + 1))
        self.rd = np.zeros((0, steps + 1))
        self._rows: dict[Any, int] = {}
        self._refs: list[Reference] = []  # kept alive: unhashable ones are keyed by id()

    def _key(self, reference: Reference) -> Any:
        try:
            hash(reference)
        except TypeError:
            return ("id", id(reference))
        return reference

    def index(self, reference: Reference) -> int:
        """The table row of ``reference`` (evaluated now if it is new)."""
        key = self._key(reference)
        j = self._rows.get(key)
        if j is None:
            r, rd = evaluate_checked(reference, self.times, self.obs_bound)
            self.r = np.vstack([self.r, r[None]])
            self.rd = np.vstack([self.rd, rd[None]])
            j = self._rows[key] = len(self._refs)
            self._refs.append(reference)
        return j

    def __len__(self) -> int:
        return len(self._refs)

    def reference(self, j: int) -> Reference:
        """The reference of table row ``j``."""
        return self._refs[j]

    def compact(self, live: NDArray[np.int64]) -> NDArray[np.int64]:
        """Drop the tables no entry of ``live`` uses; return ``live`` renumbered (``-1`` entries kept)."""
        keep = np.unique(live[live >= 0])
        refs = [self._refs[j] for j in keep.tolist()]
        self.r, self.rd = self.r[keep], self.rd[keep]
        self._refs = refs
        self._rows = {self._key(ref): j for j, ref in enumerate(refs)}
        renumber = np.full(max(1, int(keep.max()) + 1 if len(keep) else 1), -1, dtype=np.int64)
        renumber[keep] = np.arange(len(keep))
        return np.where(live >= 0, renumber[np.maximum(live, 0)], -1)

    def grow(self, steps: int) -> None:
        """Re-evaluate every table on a grid of ``steps`` periods."""
        self.times = shared_time_grid(self.dt, steps)
        self.r = np.zeros((len(self._refs), steps + 1))
        self.rd = np.zeros((len(self._refs), steps + 1))
        for j, ref in enumerate(self._refs):
            self.r[j], self.rd[j] = evaluate_checked(ref, self.times, self.obs_bound)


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
    pairs = np.array([_reference_pair(reference, float(t)) for t in times], dtype=np.float64).reshape(-1, 2)
    return pairs[:, 0].copy(), pairs[:, 1].copy()


def _reference_pair(reference: Reference, t: float) -> tuple[float, float]:
    out = reference(t)
    try:
        r, r_dot = out
        return float(r), float(r_dot)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"a reference callable must return the pair (r, r_dot) in m and m/s, got {out!r} "
            f"({type(out).__name__}) at t={t} s; return e.g. (r, 0.0) for a position held at r"
        ) from exc


def fixed_push_table(pushes: Sequence[Push], times: FloatArray) -> FloatArray:
    """Push force (N) at each of ``times`` (s) for a fixed list of pushes (no random draws)."""
    schedule = PushSchedule(tuple(pushes), np.random.default_rng(0))
    return np.fromiter((schedule.force(float(t)) for t in times), dtype=np.float64, count=len(times))


#: Steps of a random reference filled at reset in the single env; the second fill covers the rest.
FIRST_FILL = 64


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
