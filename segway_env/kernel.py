"""The compiled step of every Segway env: RK4 under zero-order hold, cost, termination, reference.

One control period of one row is :func:`step_row`: the cost terms at the period's start, ``substeps``
RK4 steps of :func:`segway_env.dynamics._accelerations` (the equations' one source, compiled here
by numba, interpreted by numpy in :func:`~segway_env.dynamics.segway_rhs`), the reward and the
fall test. :class:`~segway_env.SegwayEnv` calls it on Python floats, once per step;
:class:`~segway_env.vector.SegwayVectorEnv` calls :func:`step_rows`, a ``prange`` loop of the
same :func:`step_row` over every row (with the action clip, the delay line, the reference of the
next step and the float32 observation). The same compiled function on the same inputs gives the
same bits, so the two envs agree exactly (``tests/segway_env/test_kernel.py``); against the
numpy reference :func:`~segway_env.dynamics.rk4_step` the kernel agrees to rounding (``sin`` and
``cos`` come from libm here and from numpy's own loops there).

Compiled functions are cached on disk (``cache=True``): the first import on a machine compiles
them (:data:`compile_seconds` measures it; a few seconds), later imports load them.
Threads: the vector env runs :func:`step_rows` (parallel) or :func:`step_rows_serial`, as its
``threads`` setting and :class:`segway_env.threads.KernelThreads` choose.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

try:
    import numba
except ImportError as exc:  # pragma: no cover - numba is a required dependency
    raise ImportError(
        'segway_env needs numba for its compiled step kernel; install it with pip install "numba>=0.60,<0.70" '
        '(or reinstall: pip install "segway-gym")'
    ) from exc

from segway_env.dynamics import _accelerations

__all__ = [
    "compile_seconds",
    "constants",
    "mixture_at",
    "mixture_table",
    "observe_rows",
    "observe_single",
    "reference_rows",
    "rk4_row",
    "step_row",
    "step_rows",
    "step_rows_serial",
    "step_single",
    "warm_up",
    "write_obs",
]

_acc = numba.njit(cache=True)(_accelerations)


@numba.njit(cache=True)
def rk4_row(
    x: float, v: float, th: float, w: float, force: float, push: float, dt: float, substeps: int, m: float, p: Any
) -> tuple[float, float, float, float]:
    """``substeps`` RK4 steps over ``dt`` s with ``force``, ``push`` (N) held; rider mass ``m`` (kg),
    the other parameters from ``p = [M, m, b, l, I, g]`` (its ``m`` is not read)."""
    if substeps == 1:  # the common case, as straight-line code (a loop of one costs a third more)
        return _rk4(x, v, th, w, force, push, dt, m, p)
    h = dt / substeps
    for _ in range(substeps):
        x, v, th, w = _rk4(x, v, th, w, force, push, h, m, p)
    return x, v, th, w


@numba.njit(cache=True)
def _rk4(
    x: float, v: float, th: float, w: float, force: float, push: float, h: float, m: float, p: Any
) -> tuple[float, float, float, float]:
    """One classical RK4 step of ``h`` s (the stages of :func:`segway_env.dynamics.rk4_step`)."""
    M, b, length, inertia, g = p[0], p[2], p[3], p[4], p[5]
    hh, h6 = 0.5 * h, h / 6.0
    a1, b1 = _acc(v, math.sin(th), math.cos(th), w, force, push, M, m, b, length, inertia, g)
    v2, w2 = v + hh * a1, w + hh * b1
    th2 = th + hh * w
    a2, b2 = _acc(v2, math.sin(th2), math.cos(th2), w2, force, push, M, m, b, length, inertia, g)
    v3, w3 = v + hh * a2, w + hh * b2
    th3 = th + hh * w2
    a3, b3 = _acc(v3, math.sin(th3), math.cos(th3), w3, force, push, M, m, b, length, inertia, g)
    v4, w4 = v + h * a3, w + h * b3
    th4 = th + h * w3
    a4, b4 = _acc(v4, math.sin(th4), math.cos(th4), w4, force, push, M, m, b, length, inertia, g)
    return (
        x + h6 * (v + 2.0 * v2 + 2.0 * v3 + v4),
        v + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
        th + h6 * (w + 2.0 * w2 + 2.0 * w3 + w4),
        w + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
    )


@numba.njit(cache=True)
def step_row(
    x: float, v: float, th: float, w: float, force: float, push: float, r: float, rd: float, mass: float, c: Any, p: Any
) -> tuple[float, float, float, float, float, float, float, float, float, float, bool]:
    """One control period of one row: ``(x, v, θ, ω)`` of the next state, the five cost-rate terms
    at the period's start, the reward and whether the rider fell.

    ``c = [dt, substeps, max_force, fall_angle, track_limit, fall_penalty, q_x, q_v, q_θ, q_ω, ρ]``
    (:func:`constants`), ``p = [M, m, b, l, I, g]``, ``mass`` this row's rider mass (kg),
    ``r, rd`` the reference (m, m/s) at the period's start.
    """
    ex, ev, a = x - r, v - rd, force / c[2]
    c0 = c[6] * (ex * ex)
    c1 = c[7] * (ev * ev)
    c2 = c[8] * (th * th)
    c3 = c[9] * (w * w)
    c4 = c[10] * (a * a)
    reward = -c[0] * ((((c0 + c1) + c2) + c3) + c4)
    x, v, th, w = rk4_row(x, v, th, w, force, push, c[0], int(c[1]), mass, p)
    finite = math.isfinite(x) and math.isfinite(v) and math.isfinite(th) and math.isfinite(w)
    fell = (not finite) or abs(th) > c[3] or abs(x) > c[4]
    if fell:
        reward -= c[5]
    if not finite:  # cannot happen for finite inputs within a fall; keep the API's numbers finite
        x, v, th, w = _finite(x), _finite(v), _finite(th), _finite(w)
    return x, v, th, w, c0, c1, c2, c3, c4, reward, fell


@numba.njit(cache=True)
def _finite(value: float) -> float:
    if math.isnan(value):
        return 0.0
    return min(max(value, -1e6), 1e6)


@numba.njit(cache=True)
def mixture_at(mixtures: Any, i: int, count: int, t: float) -> tuple[float, float]:
    """``r(t)``, ``ṙ(t)`` of mixture ``mixtures[i] = [starts, levels, amplitudes, omegas]`` (``count`` segments).

    A :class:`~segway_env.references.MixtureReference`; a segment of amplitude 0 holds its level
    without evaluating the sine.
    """
    j = 0
    while j + 1 < count and mixtures[i, 0, j + 1] <= t:
        j += 1
    amp = mixtures[i, 2, j]
    if amp == 0.0:
        return mixtures[i, 1, j], 0.0
    omega = mixtures[i, 3, j]
    arg = omega * (t - mixtures[i, 0, j])
    return mixtures[i, 1, j] + amp * math.sin(arg), amp * omega * math.cos(arg)


@numba.njit(cache=True)
def mixture_table(times: Any, mixture: Any, count: int) -> tuple[Any, Any]:
    """:func:`mixture_at` of ``mixture`` (4, S) on every time of ``times``: two float64 arrays."""
    mixtures = mixture.reshape((1, mixture.shape[0], mixture.shape[1]))
    r = np.empty(times.shape[0])
    rd = np.empty(times.shape[0])
    for j in range(times.shape[0]):
        r[j], rd[j] = mixture_at(mixtures, 0, count, times[j])
    return r, rd


def _step_rows(
    actions: Any,
    active: Any,
    states: Any,
    masses: Any,
    push: Any,
    k: Any,
    r_now: Any,
    rd_now: Any,
    delay: Any,
    delay_pos: int,
    times: Any,
    ref_index: Any,
    tables_r: Any,
    tables_rd: Any,
    mixtures: Any,
    counts: Any,
    z: Any,
    noise_std: Any,
    obs_high: Any,
    c: Any,
    p: Any,
    force_limit: float,
    out: Any,
    obs: Any,
) -> None:
    """:func:`step_row` on every active row, in parallel, in place.

    Per row ``i``: the action is clipped to ±1 and scaled to N (then saturated at ``force_limit``
    and, with ``delay`` of shape ``(n, D)``, exchanged for the force of ``D`` periods ago); the
    step's cost uses the reference ``r_now, rd_now``; ``k[i]`` advances and ``r_now, rd_now``
    become the reference at ``times[k[i]]``: a table row ``ref_index[i] >= 0`` of ``tables_*``,
    or the mixture ``mixtures[i]`` (:func:`mixture_at`). ``out[i, :8]`` gets the five cost terms,
    the reward, 1.0 for a fall (else 0.0) and the applied force; ``obs[i]`` the float32
    observation (:func:`write_obs` with noise ``z[i]``). Inactive rows (being reset) are left alone.

    Compiled twice: :func:`step_rows` spreads the rows over numba's threads, :func:`step_rows_serial`
    runs them on the calling thread (a parallel region costs more than it saves for a few rows);
    each row's arithmetic is the same either way.
    """
    n = states.shape[0]
    depth = delay.shape[1]
    for i in numba.prange(n):
        if not active[i]:
            continue
        force = min(max(actions[i], -1.0), 1.0) * c[2]
        force = min(max(force, -force_limit), force_limit)
        if depth > 0:
            applied = delay[i, delay_pos]
            delay[i, delay_pos] = force
            force = applied
        x, v, th, w, c0, c1, c2, c3, c4, reward, fell = step_row(
            states[i, 0], states[i, 1], states[i, 2], states[i, 3], force, push[i], r_now[i], rd_now[i],
            masses[i], c, p,
        )  # fmt: skip
        states[i, 0], states[i, 1], states[i, 2], states[i, 3] = x, v, th, w
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = c0, c1, c2, c3, c4
        out[i, 5], out[i, 6], out[i, 7] = reward, 1.0 if fell else 0.0, force
        ki = k[i] + 1
        k[i] = ki
        j = ref_index[i]
        if j >= 0:
            r, rd = tables_r[j, ki], tables_rd[j, ki]
        else:
            r, rd = mixture_at(mixtures, i, counts[i], times[ki])
        r_now[i], rd_now[i] = r, rd
        write_obs(states, i, z, i, noise_std, r, rd, obs_high, obs)


step_rows = numba.njit(cache=True, parallel=True)(_step_rows)
step_rows_serial = numba.njit(cache=True)(_step_rows)


@numba.njit(cache=True)
def step_single(
    s: Any,
    force: float,
    push: float,
    r: float,
    rd: float,
    r1: float,
    rd1: float,
    mass: float,
    c: Any,
    p: Any,
    z: Any,
    noise_std: Any,
    obs_high: Any,
    out: Any,
    obs: Any,
) -> None:
    """The single env's step on ``s`` (4,) in place: :func:`step_row` into ``out`` (:func:`step_rows`'s
    layout, force not written), then :func:`observe_single` into ``obs`` with the next reference ``r1, rd1``."""
    x, v, th, w, c0, c1, c2, c3, c4, reward, fell = step_row(s[0], s[1], s[2], s[3], force, push, r, rd, mass, c, p)
    s[0], s[1], s[2], s[3] = x, v, th, w
    out[0], out[1], out[2], out[3], out[4], out[5], out[6] = c0, c1, c2, c3, c4, reward, 1.0 if fell else 0.0
    observe_single(s, z, noise_std, r1, rd1, obs_high, obs)


@numba.njit(cache=True)
def observe_single(s: Any, z: Any, noise_std: Any, r: float, rd: float, obs_high: Any, obs: Any) -> None:
    """:func:`write_obs` for the single env: state ``s`` (4,), noise ``z`` (d,), observation ``obs`` (d + 2,)."""
    write_obs(
        s.reshape((1, 4)), 0, z.reshape((1, z.shape[0])), 0, noise_std, r, rd, obs_high, obs.reshape((1, obs.shape[0]))
    )


@numba.njit(cache=True)
def observe_rows(rows: Any, states: Any, z: Any, noise_std: Any, r: Any, rd: Any, obs_high: Any, obs: Any) -> None:
    """:func:`write_obs` of row ``i = rows[j]`` with noise ``z[j]`` and reference ``r[i], rd[i]``."""
    for j in range(rows.shape[0]):
        i = rows[j]
        write_obs(states, i, z, j, noise_std, r[i], rd[i], obs_high, obs)


@numba.njit(cache=True)
def reference_rows(
    rows: Any, k: Any, times: Any, ref_index: Any, tables_r: Any, tables_rd: Any, mixtures: Any, counts: Any,
    r: Any, rd: Any,
) -> None:  # fmt: skip
    """``r[i], rd[i]`` at ``times[k[i]]`` for each of ``rows`` (table or mixture, as :func:`step_rows`)."""
    for j in range(rows.shape[0]):
        i = rows[j]
        t = ref_index[i]
        if t >= 0:
            r[i], rd[i] = tables_r[t, k[i]], tables_rd[t, k[i]]
        else:
            r[i], rd[i] = mixture_at(mixtures, i, counts[i], times[k[i]])


@numba.njit(cache=True)
def write_obs(
    states: Any, i: int, z: Any, zi: int, noise_std: Any, r: float, rd: float, obs_high: Any, obs: Any
) -> None:
    """The float32 observation of row ``i``: measured state (+ noise ``z[zi] · noise_std``), then ``r, ṙ``; clipped.

    ``obs`` has ``d + 2`` columns, ``d = 4`` (state) or 2 (``measured``: ``x`` and ``θ``).
    """
    d = obs.shape[1] - 2
    for q in range(d):
        src = states[i, q] if d == 4 else states[i, 2 * q]
        obs[i, q] = np.float32(src + z[zi, q] * noise_std[q])
    obs[i, d] = np.float32(r)
    obs[i, d + 1] = np.float32(rd)
    for q in range(d + 2):
        obs[i, q] = min(max(obs[i, q], -obs_high[q]), obs_high[q])


def constants(
    dt: float,
    substeps: int,
    max_force: float,
    fall_angle: float,
    track_limit: float,
    fall_penalty: float,
    weights: Any,
) -> np.ndarray[Any, np.dtype[np.float64]]:
    """The constant vector ``c`` of :func:`step_row` (float64)."""
    return np.array(
        [
            dt,
            substeps,
            max_force,
            fall_angle,
            track_limit,
            fall_penalty,
            weights.position,
            weights.velocity,
            weights.tilt,
            weights.tilt_rate,
            weights.effort,
        ],
        dtype=np.float64,
    )


#: Seconds :func:`warm_up` took in this process: compiling, or loading the on-disk cache.
compile_seconds: float | None = None


def warm_up() -> float:
    """Compile (or load from the cache) every kernel once; return and remember the seconds it took."""
    global compile_seconds
    if compile_seconds is not None:
        return compile_seconds
    start = time.perf_counter()
    c = np.array([0.01, 1, 500.0, 0.6, 5.0, 100.0, 1.0, 0.1, 1.0, 0.1, 4.0])
    p = np.array([10.0, 100.0, 0.25, 1.7, 2.5, 9.8])
    high = np.ones(6, dtype=np.float32)
    obs, states, z, std = np.zeros((1, 6), dtype=np.float32), np.zeros((1, 4)), np.zeros((1, 4)), np.zeros(4)
    step_single(states[0], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 100.0, c, p, z[0], std, high, np.zeros(8), obs[0])
    one, mix, zero = np.zeros(1, dtype=np.int64), np.zeros((1, 4, 1)), np.zeros(1)
    mixture_table(np.zeros(2), mix[0], 1)
    observe_rows(one, states, z, std, zero, zero, high, obs)
    reference_rows(one, one, np.zeros(2), one - 1, np.zeros((1, 2)), np.zeros((1, 2)), mix, one + 1, zero, zero)
    for rows_kernel in (step_rows, step_rows_serial):
        rows_kernel(
            zero, np.ones(1, dtype=np.bool_), states, np.ones(1), zero, one, zero, zero, np.zeros((1, 0)), 0,
            np.zeros(2), one, np.zeros((1, 2)), np.zeros((1, 2)), mix, one + 1, z, std, high, c, p, math.inf,
            np.zeros((1, 9)), obs,
        )  # fmt: skip
    compile_seconds = time.perf_counter() - start
    return compile_seconds
