"""The compiled step of every Segway env: clip and delay, RK4 under zero-order hold, cost, fall, reference.

Nothing of the model is written here. The formulas are plain functions beside their data, which
numpy evaluates on arrays and numba compiles for floats (``register_jitable``, inlined):

- :func:`segway_env.dynamics.rk4_stages` and :func:`~segway_env.dynamics._accelerations` (the
  integrator and the equations of motion), with :func:`segway_env.trig.sincos`;
- :func:`segway_env.cost.cost_rates` and :func:`~segway_env.cost.period_reward` (the cost terms
  and the reward);
- :func:`segway_env.rules.applied_force`, :func:`~segway_env.rules.delayed` and
  :func:`~segway_env.rules.fallen` (the action clip and saturation, the delay line, the fall test);
- :func:`segway_env.references.mixture_value` (a random reference's segment).

This module arranges them into one period of one row (:func:`period`, compiled into every
kernel) and lays rows out for speed. :func:`step_single` is the single env's step;
:func:`step_rows` (numba's threads) and :func:`step_rows_serial` (the calling thread) are the
vector env's, compiled from one source: per chunk of rows, a pass for the force (clip,
saturation, delay line), a branch-free pass for the physics, the cost and the fall over the
chunk (the compiler vectorises it: there is no libm call in it), a pass for the next reference
and one for the float32 observation. The vector env keeps its states column-wise, ``(4, n)``,
and its outputs as rows of :data:`segway_env.layout.OUTPUTS`, ``(len(OUTPUTS), n)``. The
single env and every row of the vector env run the same compiled arithmetic without fused
multiply-adds, so they agree bit for bit (``tests/segway_env/test_kernel.py``,
``tests/segway_env/test_vector.py``); numpy's evaluation of the same functions
(:func:`~segway_env.dynamics.rk4_step`, :meth:`~segway_env.CostWeights.terms`, a
:class:`~segway_env.references.MixtureReference`) gives the same bits as well.

Compiled functions are cached on disk (``cache=True``): the first import on a machine compiles
them (:data:`compile_seconds` measures it; a few seconds), later imports load them. numba keys
its cache on this file only; :func:`_refresh_cache` drops the cache when a formula's module has
changed since it was written, so editing a formula never runs stale code. Threads: see
:mod:`segway_env.threads`.
"""

from __future__ import annotations

import hashlib
import math
import time
from collections import namedtuple
from pathlib import Path
from typing import Any

import numpy as np

try:
    import numba
except ImportError as exc:  # pragma: no cover - numba is a required dependency
    raise ImportError(
        'segway_env needs numba for its compiled step kernel; install it with pip install "numba>=0.60,<0.70" '
        '(or reinstall: pip install "segway-gym")'
    ) from exc
from numba.extending import register_jitable
from numba.np.unsafe.ndarray import to_fixed_tuple

from segway_env import cost, dynamics, layout, references, rules, trig
from segway_env.cost import cost_rates, period_reward
from segway_env.dynamics import _accelerations, rk4_stages
from segway_env.layout import (
    DT,
    FALL_ANGLE,
    FALL_PENALTY,
    FELL,
    FORCE,
    FORCE_LIMIT,
    INERTIA,
    LENGTH,
    M_CART,
    MAX_FORCE,
    N_COST,
    PUSH,
    REWARD,
    SUBSTEPS,
    TRACK_LIMIT,
    WEIGHTS,
    B,
    G,
)
from segway_env.references import mixture_value
from segway_env.rules import applied_force, delayed, fallen
from segway_env.trig import sincos

__all__ = [
    "CHUNK_ROWS",
    "compile_seconds",
    "install_rows",
    "mixture_table",
    "observe_single",
    "period",
    "rk4_row",
    "step_rows",
    "step_rows_serial",
    "step_single",
    "warm_up",
]

#: The formulas' modules: the compiled code depends on them (and on this file).
_FORMULA_MODULES = (trig, dynamics, cost, rules, references, layout)
for _formula in (sincos, _accelerations, rk4_stages, cost_rates, period_reward, applied_force, delayed, fallen):
    register_jitable(inline="always", error_model="numpy")(_formula)
register_jitable(inline="always", error_model="numpy")(mixture_value)

# Division by zero gives inf/NaN as in numpy (no Python exception path, which keeps loops vectorisable).
_inline = numba.njit(inline="always", error_model="numpy")
_compiled = numba.njit(cache=True, error_model="numpy")

#: Rows per chunk of the vector kernels (the unit of work of a thread; its scratch stays in cache).
CHUNK_ROWS = 512


#: The constants inside a kernel, by name (numba compiles named tuples).
Constants = namedtuple(
    "Constants",
    [
        "dt", "substeps", "max_force", "force_limit", "fall_angle", "track_limit", "fall_penalty",
        "M", "b", "length", "inertia", "g", "weights",
    ],
)  # fmt: skip


@_inline
def _constants(c: Any) -> Any:
    """The constant vector ``c`` (:func:`segway_env.layout.constants`) as :class:`Constants`."""
    weights: Any = to_fixed_tuple(c[WEIGHTS : WEIGHTS + N_COST], N_COST)  # type: ignore[call-arg]
    return Constants(
        c[DT], int(c[SUBSTEPS]), c[MAX_FORCE], c[FORCE_LIMIT], c[FALL_ANGLE], c[TRACK_LIMIT], c[FALL_PENALTY],
        c[M_CART], c[B], c[LENGTH], c[INERTIA], c[G], weights,
    )  # fmt: skip


@_inline
def rk4_row(
    x: float, v: float, th: float, w: float, force: float, push: float, mass: float, k: Any, substeps: int
) -> Any:
    """``substeps`` RK4 steps (:func:`~segway_env.dynamics.rk4_stages`) over ``dt`` with the held forces.

    ``k`` is :class:`Constants`; ``mass`` the row's rider mass (kg).
    """
    dt, M, b, length, inertia, g = k.dt, k.M, k.b, k.length, k.inertia, k.g
    if substeps == 1:
        return rk4_stages(x, v, th, w, force, push, dt, M, mass, b, length, inertia, g)
    h = dt / substeps
    for _ in range(substeps):
        x, v, th, w = rk4_stages(x, v, th, w, force, push, h, M, mass, b, length, inertia, g)
    return x, v, th, w


@_inline
def _finite(value: float) -> float:
    return 0.0 if math.isnan(value) else min(max(value, -1e6), 1e6)


@_inline
def period(
    x: float, v: float, th: float, w: float, force: float, push: float, r: float, rd: float, mass: float, k: Any,
    substeps: int,
) -> Any:  # fmt: skip
    """One control period of one row: the next ``(x, ẋ, θ, θ̇)``, the cost rates at the period's start,
    the reward and whether the rider fell.

    ``force``, ``push`` in N (held), ``r, rd`` the reference at the period's start, ``mass`` the
    rider's (kg), ``k`` the :class:`Constants`, ``substeps`` its RK4 steps. A non-finite state (a fall) is
    replaced by finite numbers (NaN by 0, then clipped to ±1e6) so the API's numbers stay finite.
    """
    rates = cost_rates(x, v, th, w, r, rd, force / k.max_force, k.weights)
    x1, v1, th1, w1 = rk4_row(x, v, th, w, force, push, mass, k, substeps)
    fell = fallen(x1, v1, th1, w1, k.fall_angle, k.track_limit)
    reward = period_reward(rates, k.dt, fell, k.fall_penalty)
    finite = (x1 - x1 == 0.0) and (v1 - v1 == 0.0) and (th1 - th1 == 0.0) and (w1 - w1 == 0.0)
    if not finite:
        x1, v1, th1, w1 = _finite(x1), _finite(v1), _finite(th1), _finite(w1)
    return x1, v1, th1, w1, rates, reward, fell


@_inline
def _segment(mixtures: Any, i: int, count: int, t: float) -> int:
    """The segment of mixture ``mixtures[i]`` (rows ``starts, levels, amplitudes, omegas``) that holds ``t``."""
    j = 0
    while j + 1 < count and mixtures[i, 0, j + 1] <= t:
        j += 1
    return j


@_compiled
def mixture_table(times: Any, mixture: Any, count: int) -> tuple[Any, Any]:
    """``r``, ``ṙ`` of ``mixture`` (4, S; ``count`` segments) on every time of ``times``: two float64 arrays."""
    mixtures = mixture.reshape((1, mixture.shape[0], mixture.shape[1]))
    r = np.empty(times.shape[0])
    rd = np.empty(times.shape[0])
    for q in range(times.shape[0]):
        j = _segment(mixtures, 0, count, times[q])
        r[q], rd[q] = mixture_value(
            mixtures[0, 1, j], mixtures[0, 2, j], mixtures[0, 3, j], times[q] - mixtures[0, 0, j]
        )
    return r, rd


@_inline
def _write_obs(
    x: float,
    v: float,
    th: float,
    w: float,
    noise: Any,
    zi: int,
    std: Any,
    r: float,
    rd: float,
    high: Any,
    obs: Any,
    oi: int,
) -> None:
    """The float32 observation into ``obs[oi]``: measured state (+ ``noise[zi] · std``), then ``r, ṙ``; clipped.

    ``obs`` has ``d + 2`` columns, ``d = 4`` (the state) or 2 (``measured``: ``x`` and ``θ``).
    """
    d = obs.shape[1] - 2
    if d == 4:
        obs[oi, 0] = np.float32(x + noise[zi, 0] * std[0])
        obs[oi, 1] = np.float32(v + noise[zi, 1] * std[1])
        obs[oi, 2] = np.float32(th + noise[zi, 2] * std[2])
        obs[oi, 3] = np.float32(w + noise[zi, 3] * std[3])
    else:
        obs[oi, 0] = np.float32(x + noise[zi, 0] * std[0])
        obs[oi, 1] = np.float32(th + noise[zi, 1] * std[1])
    obs[oi, d] = np.float32(r)
    obs[oi, d + 1] = np.float32(rd)
    for q in range(d + 2):
        obs[oi, q] = min(max(obs[oi, q], -high[q]), high[q])


@_compiled
def step_single(
    action: float, s: Any, push: float, r: float, rd: float, r1: float, rd1: float, mass: float, c: Any,
    line: Any, position: int, noise: Any, std: Any, high: Any, out: Any, obs: Any,
) -> None:  # fmt: skip
    """The single env's step on the state ``s`` (4,) in place.

    The action is clipped, saturated and passed through the delay line ``line`` (empty: no delay;
    ``position`` its oldest slot); :func:`period` from the reference ``r, rd``; ``out`` gets the
    row's :data:`~segway_env.layout.OUTPUTS`, ``obs`` (d + 2,) the observation with the next
    reference ``r1, rd1`` and the noise ``noise`` (d,).
    """
    k = _constants(c)
    force = applied_force(action, k.max_force, k.force_limit)
    if line.shape[0] > 0:
        force = delayed(line, position, force)
    x, v, th, w, rates, reward, fell = period(s[0], s[1], s[2], s[3], force, push, r, rd, mass, k, k.substeps)
    s[0], s[1], s[2], s[3] = x, v, th, w
    for j in range(N_COST):
        out[j] = rates[j]
    out[REWARD], out[FELL], out[FORCE], out[PUSH] = reward, 1.0 if fell else 0.0, force, push
    _write_obs(
        x, v, th, w, noise.reshape((1, noise.shape[0])), 0, std, r1, rd1, high, obs.reshape((1, obs.shape[0])), 0
    )


@_compiled
def observe_single(s: Any, noise: Any, std: Any, r: float, rd: float, high: Any, obs: Any) -> None:
    """The single env's observation of the state ``s`` (4,) with noise ``noise`` (d,) into ``obs`` (d + 2,)."""
    _write_obs(
        s[0],
        s[1],
        s[2],
        s[3],
        noise.reshape((1, noise.shape[0])),
        0,
        std,
        r,
        rd,
        high,
        obs.reshape((1, obs.shape[0])),
        0,
    )


@_inline
def _reference(
    i: int, t: float, kk: int, ref_index: Any, tables_r: Any, tables_rd: Any, mixtures: Any, counts: Any
) -> Any:
    """``r, ṙ`` of row ``i`` at step ``kk`` (time ``t``): its table row, or its mixture."""
    j = ref_index[i]
    if j >= 0:
        return tables_r[j, kk], tables_rd[j, kk]
    seg = _segment(mixtures, i, counts[i], t)
    return mixture_value(mixtures[i, 1, seg], mixtures[i, 2, seg], mixtures[i, 3, seg], t - mixtures[i, 0, seg])


@_compiled
def install_rows(
    rows: Any, states0: Any, masses0: Any, mix0: Any, counts0: Any, index: Any, states: Any, masses: Any, k: Any,
    mass_stepped: Any, delay: Any, mixtures: Any, counts: Any, ref_index: Any, times: Any, tables_r: Any,
    tables_rd: Any, r_now: Any, rd_now: Any, noise: Any, std: Any, high: Any, obs: Any, c: Any, out: Any,
) -> None:  # fmt: skip
    """Install new episodes on ``rows`` of the vector env's arrays (the arguments of :func:`step_rows`).

    Row ``i = rows[j]`` gets the state ``states0[j]``, the rider mass ``masses0[j]``, step 0, an
    empty delay line, the mixture ``mix0[j]`` (``counts0[j]`` segments) or the reference table
    ``index[j] >= 0``, its reference at ``t = 0``, its observation with noise ``noise[j]``, and in
    ``out`` the cost terms of that state at action 0 (the other outputs 0).
    """
    kc = _constants(c)
    for j in range(rows.shape[0]):
        i = rows[j]
        for q in range(4):
            states[q, i] = states0[j, q]
        masses[i], k[i], mass_stepped[i] = masses0[j], 0, False
        for q in range(delay.shape[1]):
            delay[i, q] = 0.0
        for q in range(mix0.shape[1]):
            for col in range(mix0.shape[2]):
                mixtures[i, q, col] = mix0[j, q, col]
        counts[i], ref_index[i] = counts0[j], index[j]
        r, rd = _reference(i, times[0], 0, ref_index, tables_r, tables_rd, mixtures, counts)
        r_now[i], rd_now[i] = r, rd
        x, v, th, w = states[0, i], states[1, i], states[2, i], states[3, i]
        _write_obs(x, v, th, w, noise, j, std, r, rd, high, obs, i)
        rates = cost_rates(x, v, th, w, r, rd, 0.0, kc.weights)
        for q in range(N_COST):
            out[q, i] = rates[q]
        for q in range(N_COST, out.shape[0]):
            out[q, i] = 0.0


@_inline
def _rk4_pass(
    k: Any, substeps: int, force: Any, active: Any, X: Any, V: Any, T: Any, W: Any, masses: Any, push: Any
) -> None:
    """:func:`rk4_row` on the active rows of one chunk, in place: 1-D views of one length (the states' rows
    ``X, V, T, W``); no branch and no call, so the compiler vectorises it.

    ``substeps`` is passed apart so that a caller's constant 1 makes the RK4 loop straight-line code.
    """
    for j in range(X.shape[0]):
        x, v, th, w = X[j], V[j], T[j], W[j]
        x1, v1, th1, w1 = rk4_row(x, v, th, w, force[j], push[j], masses[j], k, substeps)
        go = active[j]
        X[j] = x1 if go else x
        V[j] = v1 if go else v
        T[j] = th1 if go else th
        W[j] = w1 if go else w


@_inline
def _physics(
    lo: int, hi: int, k: Any, force: Any, active: Any, states: Any, masses: Any, push: Any, r_now: Any,
    rd_now: Any, out: Any,
) -> None:  # fmt: skip
    """:func:`period` of rows ``lo:hi`` in three passes: the cost at the start, RK4, then the fall and the reward.

    The same formulas in the same order as :func:`period`, so the same bits; the RK4 pass alone is
    vectorised. Inactive rows keep their state (their outputs are not read).
    """
    for i in range(lo, hi):
        f = force[i - lo]
        rates = cost_rates(
            states[0, i], states[1, i], states[2, i], states[3, i], r_now[i], rd_now[i], f / k.max_force, k.weights
        )
        for j in range(N_COST):
            out[j, i] = rates[j]
        out[FORCE, i] = f
        out[PUSH, i] = push[i]
    go, pushes, masses_lo = active[lo:hi], push[lo:hi], masses[lo:hi]
    X, V, T, W = states[0, lo:hi], states[1, lo:hi], states[2, lo:hi], states[3, lo:hi]
    if k.substeps == 1:
        _rk4_pass(k, 1, force, go, X, V, T, W, masses_lo, pushes)
    else:
        _rk4_pass(k, k.substeps, force, go, X, V, T, W, masses_lo, pushes)
    for i in range(lo, hi):
        x1, v1, th1, w1 = states[0, i], states[1, i], states[2, i], states[3, i]
        fell = fallen(x1, v1, th1, w1, k.fall_angle, k.track_limit)
        rates = to_fixed_tuple(out[:N_COST, i], N_COST)  # type: ignore[call-arg]
        out[REWARD, i] = period_reward(rates, k.dt, fell, k.fall_penalty)
        out[FELL, i] = 1.0 if fell else 0.0
        if not ((x1 - x1 == 0.0) and (v1 - v1 == 0.0) and (th1 - th1 == 0.0) and (w1 - w1 == 0.0)):
            states[0, i], states[1, i], states[2, i], states[3, i] = _finite(x1), _finite(v1), _finite(th1), _finite(w1)


@_compiled
def _step_chunk(
    lo: int, hi: int, actions: Any, active: Any, states: Any, masses: Any, push: Any, k: Any, r_now: Any,
    rd_now: Any, delay: Any, delay_pos: int, times: Any, ref_index: Any, tables_r: Any, tables_rd: Any,
    mixtures: Any, counts: Any, noise: Any, std: Any, high: Any, c: Any, out: Any, obs: Any,
) -> None:  # fmt: skip
    """Rows ``lo:hi`` of :func:`step_rows`: the force pass, the physics pass, the reference and observation pass."""
    kc = _constants(c)
    force = np.empty(hi - lo)
    for i in range(lo, hi):
        f = applied_force(actions[i], kc.max_force, kc.force_limit)
        if delay.shape[1] > 0 and active[i]:
            f = delayed(delay[i], delay_pos, f)
        force[i - lo] = f
    _physics(lo, hi, kc, force, active, states, masses, push, r_now, rd_now, out)
    for i in range(lo, hi):
        if active[i]:
            ki = k[i] + 1
            k[i] = ki
            r_now[i], rd_now[i] = _reference(i, times[ki], ki, ref_index, tables_r, tables_rd, mixtures, counts)
            _write_obs(
                states[0, i], states[1, i], states[2, i], states[3, i], noise, i, std, r_now[i], rd_now[i], high,
                obs, i,
            )  # fmt: skip


def _step_rows(
    actions: Any, active: Any, states: Any, masses: Any, push: Any, k: Any, r_now: Any, rd_now: Any,
    delay: Any, delay_pos: int, times: Any, ref_index: Any, tables_r: Any, tables_rd: Any, mixtures: Any,
    counts: Any, noise: Any, std: Any, high: Any, c: Any, out: Any, obs: Any,
) -> None:  # fmt: skip
    """One period of every active row, in place (the vector env's step).

    Per row ``i``: the action is clipped, saturated and, with ``delay`` of shape ``(n, D)``,
    exchanged for the force of ``D`` periods ago; :func:`period` from ``states[:, i]`` (shape
    ``(4, n)``) with the reference ``r_now, rd_now``; ``out[:, i]`` gets the row's
    :data:`~segway_env.layout.OUTPUTS`; ``k[i]`` advances and ``r_now, rd_now`` become the
    reference at ``times[k[i]]`` (a table row ``ref_index[i] >= 0`` of ``tables_*``, or the
    mixture ``mixtures[i]``); ``obs[i]`` the float32 observation with noise ``noise[i]``. Inactive
    rows (being reset) keep their state, step index, delay line, reference and observation.

    Compiled twice (:func:`step_rows` over numba's threads, :func:`step_rows_serial` on the
    calling thread); both run chunks of :data:`CHUNK_ROWS` rows through one compiled chunk
    function, so each row's arithmetic is the same either way.
    """
    n = states.shape[1]
    chunks = (n + CHUNK_ROWS - 1) // CHUNK_ROWS
    for chunk in numba.prange(chunks):
        lo = chunk * CHUNK_ROWS
        _step_chunk(
            lo, min(n, lo + CHUNK_ROWS), actions, active, states, masses, push, k, r_now, rd_now, delay, delay_pos,
            times, ref_index, tables_r, tables_rd, mixtures, counts, noise, std, high, c, out, obs,
        )  # fmt: skip


step_rows = numba.njit(cache=True, parallel=True, error_model="numpy")(_step_rows)
step_rows_serial = numba.njit(cache=True, error_model="numpy")(_step_rows)
_KERNELS = (
    _step_chunk,
    install_rows,
    mixture_table,
    step_single,
    observe_single,
    step_rows,
    step_rows_serial,
)


def _refresh_cache() -> None:
    """Drop the kernels' on-disk cache if a formula's module changed since it was written.

    numba invalidates a cached function when its own file changes, not when a function it
    compiled in from another module does; a digest of those modules' sources, kept beside the
    cache, closes that gap.
    """
    digest = hashlib.sha256(b"".join(Path(m.__file__ or "").read_bytes() for m in _FORMULA_MODULES)).hexdigest()
    try:
        locator = step_rows._cache._cache_path  # type: ignore[attr-defined]
        stamp = Path(locator) / "segway_env_formulas.sha256"
        if stamp.exists() and stamp.read_text(encoding="utf-8") == digest:
            return
        for dispatcher in _KERNELS:
            dispatcher._cache.flush()  # type: ignore[union-attr]
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest, encoding="utf-8")
    except (AttributeError, OSError):  # pragma: no cover - another numba, or a read-only cache
        return


_refresh_cache()

#: Seconds :func:`warm_up` took in this process: compiling, or loading the on-disk cache.
compile_seconds: float | None = None


def warm_up() -> float:
    """Compile (or load from the cache) every kernel once; return and remember the seconds it took."""
    global compile_seconds
    if compile_seconds is not None:
        return compile_seconds
    from segway_env.config import EnvConfig

    start = time.perf_counter()
    c = layout.constants(EnvConfig())
    high = np.ones(6, dtype=np.float32)
    obs, states, z, std = np.zeros((1, 6), dtype=np.float32), np.zeros((4, 1)), np.zeros((1, 4)), np.zeros(4)
    out = np.zeros((len(layout.OUTPUTS), 1))
    step_single(
        0.0, states[:, 0].copy(), 0.0, 0.0, 0.0, 0.0, 0.0, 100.0, c, np.zeros(0), 0, z[0], std, high, out[:, 0], obs[0]
    )
    observe_single(np.zeros(4), z[0], std, 0.0, 0.0, high, obs[0])
    one, mix, zero = np.zeros(1, dtype=np.int64), np.zeros((1, 4, 1)), np.zeros(1)
    mixture_table(np.zeros(2), mix[0], 1)
    install_rows(
        one, np.zeros((1, 4)), np.ones(1), mix, one + 1, one - 1, states, np.ones(1), one.copy(), np.zeros(1, np.bool_),
        np.zeros((1, 0)), mix.copy(), one + 1, one - 1, np.zeros(2), np.zeros((1, 2)), np.zeros((1, 2)), zero, zero,
        z, std, high, obs, c, out,
    )  # fmt: skip
    for rows_kernel in (step_rows, step_rows_serial):
        rows_kernel(
            zero, np.ones(1, dtype=np.bool_), states, np.ones(1), zero, one, zero, zero, np.zeros((1, 0)), 0,
            np.zeros(2), one, np.zeros((1, 2)), np.zeros((1, 2)), mix, one + 1, z, std, high, c, out, obs,
        )  # fmt: skip
    compile_seconds = time.perf_counter() - start
    return compile_seconds
