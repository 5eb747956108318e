"""The vector env's compiled step: every row's period, its flags and ``info``, and the episode starts.

(Over 400 lines: the passes of one compiled step and the starts it installs share their array
layout; split, each half would restate it.)

:func:`step_rows` (numba's threads) and :func:`step_rows_serial` (the calling thread) are compiled
from one source. Per chunk of :data:`CHUNK_ROWS` rows: a pass for the force (clip, saturation,
delay line), the physics of :func:`segway_env.kernel.period` in three passes (the cost at the
period's start, a branch-free RK4 pass the compiler vectorises, the fall and the reward), the next
reference (a table row, or the row's mixture: the segment search per row, then
:func:`~segway_env.references.mixture_value` in a branch-free pass), the float32 observation,
and the row's report: reward, ``terminated``, ``truncated``, ``done`` and the ``info`` columns of
:data:`segway_env.layout.ROW_INFO`. Then, still in the chunk (on its thread), the chunk's rows
that start an episode this step are installed from uniform numbers (:func:`install_uniform`'s
loop): the vector env draws those numbers with one ``Generator.random`` call, so a step with
resets is still one compiled call. Last, a serial pass lists the rows that are done (the next
step's starts), so the vector env needs no pass of its own to find them.

The states are column-wise, ``(4, n)``; ``out`` is ``(len(ROW_INFO), n)``. Every formula is the
single env's (:mod:`segway_env.kernel` inlines them from their modules), so each row is the
single env bit for bit.
"""

from __future__ import annotations

import time
import types
from typing import Any

import numba
import numpy as np
from numba.extending import register_jitable
from numba.np.unsafe.ndarray import to_fixed_tuple

from segway_env import kernel, layout
from segway_env.cost import cost_rates, period_reward
from segway_env.kernel import _constants, _finite, _reference, _segment, _write_obs, refresh_cache, rk4_row
from segway_env.layout import (
    FELL,
    FORCE,
    N_COST,
    OUTPUTS,
    PUSH,
    REFERENCE,
    REFERENCE_RATE,
    REWARD,
    RIDER_MASS,
    STARTS,
    TIME,
)
from segway_env.references import mixture_row, mixture_value
from segway_env.rules import applied_force, delayed, fallen

__all__ = [
    "CHUNK_ROWS",
    "compile_seconds",
    "fill_mixtures",
    "install_rows",
    "install_uniform",
    "load_actions",
    "step_rows",
    "step_rows_serial",
    "warm_up",
]

_inline = numba.njit(inline="always", error_model="numpy")
_compiled = numba.njit(cache=True, error_model="numpy")
register_jitable(error_model="numpy")(mixture_row)  # a call: inlining it corrupted the caller's variables

#: Rows per chunk of the vector kernels (the unit of work of a thread; its scratch stays in cache).
CHUNK_ROWS = 512
_N_OUT = len(OUTPUTS)
(_SCALE, _MASS_DRAWN, _MASS_LOW, _MASS_HIGH, _HORIZON, _MAX_LEVEL, _MAX_AMP, _OMEGA_LOW, _OMEGA_HIGH, _SEG_LOW,
 _SEG_HIGH, _SINE_P, _COLUMNS) = range(len(STARTS))  # fmt: skip


@_compiled
def fill_mixtures(
    u: Any, horizon: float, max_level: float, max_amplitude: float, omega_low: float, omega_high: float,
    segment_low: float, segment_high: float, sine_probability: float, mix: Any, counts: Any,
) -> None:  # fmt: skip
    """:func:`~segway_env.references.mixture_row` of every row of ``mix`` (k, 4, S) from ``u`` (5 blocks of k·S)."""
    k, cols = mix.shape[0], mix.shape[2]
    for i in range(k):
        counts[i] = mixture_row(
            u, i * cols, k * cols, cols, horizon, max_level, max_amplitude, omega_low, omega_high, segment_low,
            segment_high, sine_probability, mix, i,
        )  # fmt: skip


@_compiled
def load_actions(actions: Any, out: Any) -> int:
    """Copy ``actions`` (1-D, float32 or float64) into ``out`` as float64; return how many are not finite."""
    bad = 0
    for i in range(actions.shape[0]):
        value = np.float64(actions[i])
        out[i] = value
        bad += 0 if value - value == 0.0 else 1
    return bad


@_inline
def _report_info(i: int, k: Any, times: Any, masses: Any, r_now: Any, rd_now: Any, states: Any, out: Any,
                 state_out: Any) -> None:  # fmt: skip
    """Row ``i``'s ``info`` columns: time, rider mass, reference, its rate and the state."""
    out[TIME, i] = times[k[i]]
    out[RIDER_MASS, i] = masses[i]
    out[REFERENCE, i] = r_now[i]
    out[REFERENCE_RATE, i] = rd_now[i]
    for q in range(4):
        state_out[i, q] = states[q, i]


@_inline
def _install_row(
    i: int, j: int, kc: Any, states: Any, masses: Any, k: Any, mass_stepped: Any, delay: Any, mixtures: Any,
    counts: Any, ref_index: Any, times: Any, tables_r: Any, tables_rd: Any, r_now: Any, rd_now: Any, noise: Any,
    std: Any, high: Any, obs: Any, out: Any, state_out: Any,
) -> None:  # fmt: skip
    """Step 0 of row ``i``, whose state, mass and reference are in place: its reference, observation
    (noise ``noise[j]``), cost terms at action 0 (the other outputs 0) and ``info`` columns."""
    k[i], mass_stepped[i] = 0, False
    for q in range(delay.shape[1]):
        delay[i, q] = 0.0
    r, rd = _reference(i, times[0], 0, ref_index, tables_r, tables_rd, mixtures, counts)
    r_now[i], rd_now[i] = r, rd
    x, v, th, w = states[0, i], states[1, i], states[2, i], states[3, i]
    _write_obs(x, v, th, w, noise, j, std, r, rd, high, obs, i)
    rates = cost_rates(x, v, th, w, r, rd, 0.0, kc.weights)
    for q in range(N_COST):
        out[q, i] = rates[q]
    for q in range(N_COST, _N_OUT):
        out[q, i] = 0.0
    _report_info(i, k, times, masses, r_now, rd_now, states, out, state_out)


@_compiled
def install_rows(
    rows: Any, states0: Any, masses0: Any, mix0: Any, counts0: Any, index: Any, states: Any, masses: Any, k: Any,
    mass_stepped: Any, delay: Any, mixtures: Any, counts: Any, ref_index: Any, times: Any, tables_r: Any,
    tables_rd: Any, r_now: Any, rd_now: Any, noise: Any, std: Any, high: Any, obs: Any, c: Any, out: Any,
    state_out: Any,
) -> None:  # fmt: skip
    """Install new episodes on ``rows`` of the vector env's arrays (the arguments of :func:`step_rows`).

    Row ``i = rows[j]`` gets the state ``states0[j]``, the rider mass ``masses0[j]``, step 0, an
    empty delay line, the mixture ``mix0[j]`` (``counts0[j]`` segments) or the reference table
    ``index[j] >= 0``, its reference at ``t = 0``, its observation with noise ``noise[j]``, in
    ``out`` the cost terms of that state at action 0 (the other outputs 0) and its ``info`` columns.
    """
    kc = _constants(c)
    for j in range(rows.shape[0]):
        i = rows[j]
        for q in range(4):
            states[q, i] = states0[j, q]
        masses[i] = masses0[j]
        for q in range(mix0.shape[1]):
            for col in range(mix0.shape[2]):
                mixtures[i, q, col] = mix0[j, q, col]
        counts[i], ref_index[i] = counts0[j], index[j]
        _install_row(
            i, j, kc, states, masses, k, mass_stepped, delay, mixtures, counts, ref_index, times, tables_r, tables_rd,
            r_now, rd_now, noise, std, high, obs, out, state_out,
        )  # fmt: skip


@_inline
def _install_uniform(
    rows: Any, first: int, last: int, u: Any, d: Any, kc: Any, states: Any, masses: Any, k: Any, mass_stepped: Any,
    delay: Any, mixtures: Any, counts: Any, ref_index: Any, times: Any, tables_r: Any, tables_rd: Any, r_now: Any,
    rd_now: Any, noise: Any, std: Any, high: Any, obs: Any, out: Any, state_out: Any,
) -> None:  # fmt: skip
    """Episode starts of ``rows[first:last]`` of ``rows`` (m in all) from ``u``, the m·(4 + masses + 5·S)
    numbers of one ``Generator.random``.

    The order of ``segway_env.episode.draw_starts`` for m plain rows with random references: the
    states ``(m, 4)``, the masses ``(m,)`` (when ``d`` draws them), the five mixture blocks
    ``(m, S)``; ``low + (high - low) · u`` is ``Generator.uniform``'s arithmetic, so these are the
    numbers of those separate calls. ``d`` is :func:`segway_env.layout.start_constants`. Start
    ``j`` reads only its own numbers, so any slice of the starts can be installed apart.
    """
    m = rows.shape[0]
    scale, cols = d[_SCALE], int(d[_COLUMNS])
    n_mass = m if d[_MASS_DRAWN] != 0.0 else 0
    low, high_mass = d[_MASS_LOW], d[_MASS_HIGH]
    for j in range(first, last):
        i = rows[j]
        for q in range(4):
            states[q, i] = -scale + (scale - -scale) * u[4 * j + q]
        masses[i] = low + (high_mass - low) * u[4 * m + j] if n_mass else low
        count = mixture_row(
            u, 4 * m + n_mass + j * cols, m * cols, cols, d[_HORIZON], d[_MAX_LEVEL], d[_MAX_AMP], d[_OMEGA_LOW],
            d[_OMEGA_HIGH], d[_SEG_LOW], d[_SEG_HIGH], d[_SINE_P], mixtures, i,
        )  # fmt: skip
        counts[i], ref_index[i] = max(count, 1), -1
        _install_row(
            i, j, kc, states, masses, k, mass_stepped, delay, mixtures, counts, ref_index, times, tables_r, tables_rd,
            r_now, rd_now, noise, std, high, obs, out, state_out,
        )  # fmt: skip


@_compiled
def _install_range(
    rows: Any, first: int, last: int, u: Any, d: Any, states: Any, masses: Any, k: Any, mass_stepped: Any,
    delay: Any, mixtures: Any, counts: Any, ref_index: Any, times: Any, tables_r: Any, tables_rd: Any, r_now: Any,
    rd_now: Any, noise: Any, std: Any, high: Any, obs: Any, c: Any, out: Any, state_out: Any,
) -> None:  # fmt: skip
    """:func:`install_uniform` of the starts ``first:last`` of ``rows`` alone (one chunk's, in :func:`step_rows`)."""
    _install_uniform(
        rows, first, last, u, d, _constants(c), states, masses, k, mass_stepped, delay, mixtures, counts, ref_index,
        times, tables_r, tables_rd, r_now, rd_now, noise, std, high, obs, out, state_out,
    )  # fmt: skip


@_compiled
def install_uniform(
    rows: Any, u: Any, d: Any, states: Any, masses: Any, k: Any, mass_stepped: Any, delay: Any, mixtures: Any,
    counts: Any, ref_index: Any, times: Any, tables_r: Any, tables_rd: Any, r_now: Any, rd_now: Any, noise: Any,
    std: Any, high: Any, obs: Any, c: Any, out: Any, state_out: Any,
) -> None:  # fmt: skip
    """Install new episodes on ``rows`` from uniform numbers ``u`` (:func:`_install_uniform`), as :func:`install_rows`."""
    _install_range(
        rows, 0, rows.shape[0], u, d, states, masses, k, mass_stepped, delay, mixtures, counts, ref_index, times,
        tables_r, tables_rd, r_now, rd_now, noise, std, high, obs, c, out, state_out,
    )  # fmt: skip


@_inline
def _rk4_pass(
    k: Any, substeps: int, force: Any, active: Any, X: Any, V: Any, T: Any, W: Any, masses: Any, push: Any
) -> None:
    """:func:`~segway_env.kernel.rk4_row` on the active rows of one chunk, in place: 1-D views of one length (the
    states' rows ``X, V, T, W``); no branch and no call, so the compiler vectorises it.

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


@_compiled
def _physics(
    lo: int, hi: int, k: Any, force: Any, active: Any, states: Any, masses: Any, push: Any, r_now: Any,
    rd_now: Any, out: Any,
) -> None:  # fmt: skip
    """:func:`~segway_env.kernel.period` of rows ``lo:hi`` in three passes: the cost at the start, RK4, then the
    fall and the reward.

    The same formulas in the same order as ``period``, so the same bits; the RK4 pass alone is
    vectorised. Inactive rows keep their state (their outputs are overwritten by their install).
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
    for i in range(lo, hi):  # no branch: selects only
        x1, v1, th1, w1 = states[0, i], states[1, i], states[2, i], states[3, i]
        fell = fallen(x1, v1, th1, w1, k.fall_angle, k.track_limit)
        rates = to_fixed_tuple(out[:N_COST, i], N_COST)  # type: ignore[call-arg]
        out[REWARD, i] = period_reward(rates, k.dt, fell, k.fall_penalty)
        out[FELL, i] = 1.0 if fell else 0.0
        ok = (x1 - x1 == 0.0) & (v1 - v1 == 0.0) & (th1 - th1 == 0.0) & (w1 - w1 == 0.0)
        states[0, i] = x1 if ok else _finite(x1)
        states[1, i] = v1 if ok else _finite(v1)
        states[2, i] = th1 if ok else _finite(th1)
        states[3, i] = w1 if ok else _finite(w1)


@_compiled
def _next_reference(
    lo: int, hi: int, active: Any, k: Any, times: Any, ref_index: Any, tables_r: Any, tables_rd: Any,
    mixtures: Any, counts: Any, r_now: Any, rd_now: Any,
) -> None:  # fmt: skip
    """Advance the step index of the active rows ``lo:hi`` and set their reference at the new time.

    A table row is read; a mixture's segment is found row by row, then
    :func:`~segway_env.references.mixture_value` runs over the chunk without a branch (vectorised).
    """
    seg = np.zeros((4, hi - lo))  # level, amplitude, omega, time into the segment
    for i in range(lo, hi):
        if active[i]:
            ki = k[i] + 1
            k[i] = ki
            t = times[ki]
            if ref_index[i] >= 0:
                r_now[i], rd_now[i] = tables_r[ref_index[i], ki], tables_rd[ref_index[i], ki]
            else:
                s = _segment(mixtures, i, counts[i], t)
                j = i - lo
                seg[0, j], seg[1, j], seg[2, j] = mixtures[i, 1, s], mixtures[i, 2, s], mixtures[i, 3, s]
                seg[3, j] = t - mixtures[i, 0, s]
    value = np.empty((2, hi - lo))
    for j in range(hi - lo):
        value[0, j], value[1, j] = mixture_value(seg[0, j], seg[1, j], seg[2, j], seg[3, j])
    for i in range(lo, hi):
        if active[i] and ref_index[i] < 0:
            r_now[i], rd_now[i] = value[0, i - lo], value[1, i - lo]


@_compiled
def _step_chunk(
    lo: int, hi: int, actions: Any, active: Any, states: Any, masses: Any, push: Any, k: Any, r_now: Any,
    rd_now: Any, delay: Any, delay_pos: int, times: Any, ref_index: Any, tables_r: Any, tables_rd: Any,
    mixtures: Any, counts: Any, noise: Any, std: Any, high: Any, c: Any, max_steps: int, out: Any, obs: Any,
    state_out: Any, reward: Any, terminated: Any, truncated: Any, done: Any,
) -> None:  # fmt: skip
    """Rows ``lo:hi`` of :func:`step_rows`: force, physics, reference, observation and report passes."""
    kc = _constants(c)
    force = np.empty(hi - lo)
    for i in range(lo, hi):
        f = applied_force(actions[i], kc.max_force, kc.force_limit)
        if delay.shape[1] > 0 and active[i]:
            f = delayed(delay[i], delay_pos, f)
        force[i - lo] = f
    _physics(lo, hi, kc, force, active, states, masses, push, r_now, rd_now, out)
    _next_reference(lo, hi, active, k, times, ref_index, tables_r, tables_rd, mixtures, counts, r_now, rd_now)
    _report(
        lo, hi, active, states, masses, k, r_now, rd_now, times, noise, std, high, max_steps, out, obs, state_out,
        reward, terminated, truncated, done,
    )  # fmt: skip


@_compiled
def _report(
    lo: int, hi: int, active: Any, states: Any, masses: Any, k: Any, r_now: Any, rd_now: Any, times: Any,
    noise: Any, std: Any, high: Any, max_steps: int, out: Any, obs: Any, state_out: Any, reward: Any,
    terminated: Any, truncated: Any, done: Any,
) -> None:  # fmt: skip
    """Rows ``lo:hi`` after their period: observation, flags and ``info`` columns."""
    for i in range(lo, hi):  # an inactive row's observation is its install's to write
        _write_obs(
            states[0, i], states[1, i], states[2, i], states[3, i], noise, i, std, r_now[i], rd_now[i], high, obs, i
        )
        go = active[i]
        fell = go & (out[FELL, i] != 0.0)
        cut = go & (k[i] >= max_steps)
        reward[i] = out[REWARD, i] if go else 0.0
        terminated[i], truncated[i], done[i] = fell, cut, fell | cut
        _report_info(i, k, times, masses, r_now, rd_now, states, out, state_out)


def _step_rows(
    actions: Any, active: Any, states: Any, masses: Any, push: Any, k: Any, r_now: Any, rd_now: Any,
    delay: Any, delay_pos: int, times: Any, ref_index: Any, tables_r: Any, tables_rd: Any, mixtures: Any,
    counts: Any, noise: Any, std: Any, high: Any, c: Any, max_steps: int, out: Any, obs: Any, state_out: Any,
    reward: Any, terminated: Any, truncated: Any, done: Any, rows: Any, u: Any, d: Any, reset_noise: Any,
    mass_stepped: Any, done_rows: Any,
) -> int:  # fmt: skip
    """One period of every active row, in place (the vector env's step; the caller checks that the
    actions are finite); returns how many rows are done, whose indices it writes, ascending, into
    ``done_rows[:count]``.

    Per row ``i``: the action is clipped, saturated and, with ``delay`` of shape ``(n, D)``,
    exchanged for the force of ``D`` periods ago; :func:`~segway_env.kernel.period` from
    ``states[:, i]`` (shape ``(4, n)``) with the reference ``r_now, rd_now``; ``out[:, i]`` gets
    the row's :data:`~segway_env.layout.ROW_INFO`, ``state_out[i]`` its state; ``k[i]`` advances
    and ``r_now, rd_now`` become the reference at ``times[k[i]]`` (a table row ``ref_index[i] >=
    0`` of ``tables_*``, or the mixture ``mixtures[i]``); ``obs[i]`` the float32 observation with
    noise ``noise[i]``; ``reward``, ``terminated`` (a fall), ``truncated`` (``k[i] >=
    max_steps``) and ``done`` (either) the step's flags. Inactive rows (being reset) keep their
    state, step index, delay line and reference and report reward 0, not done; their observation is
    overwritten (the caller installs them right after: every inactive row starts an episode). Then
    ``rows`` (ascending) start new episodes from ``u`` (:func:`install_uniform`, with ``d`` and
    the noise ``reset_noise``; their ``mass_stepped`` flag is cleared), each in its chunk right
    after the chunk's periods; pass an empty ``rows`` to start none.

    Compiled twice (:func:`step_rows` over numba's threads, :func:`step_rows_serial` on the
    calling thread); both run chunks of :data:`CHUNK_ROWS` rows through one compiled chunk
    function, so each row's arithmetic is the same either way.
    """
    n = states.shape[1]
    chunks = (n + CHUNK_ROWS - 1) // CHUNK_ROWS
    for chunk in numba.prange(chunks):
        lo = chunk * CHUNK_ROWS
        hi = min(n, lo + CHUNK_ROWS)
        _step_chunk(
            lo, hi, actions, active, states, masses, push, k, r_now, rd_now, delay, delay_pos, times, ref_index,
            tables_r, tables_rd, mixtures, counts, noise, std, high, c, max_steps, out, obs, state_out, reward,
            terminated, truncated, done,
        )  # fmt: skip
        first, last = int(np.searchsorted(rows, lo)), int(np.searchsorted(rows, hi))
        if last > first:
            _install_range(
                rows, first, last, u, d, states, masses, k, mass_stepped, delay, mixtures, counts, ref_index, times,
                tables_r, tables_rd, r_now, rd_now, reset_noise, std, high, obs, c, out, state_out,
            )  # fmt: skip
    count = 0
    for i in range(n):
        if done[i]:
            done_rows[count] = i
            count += 1
    return count


def _named(fn: Any, name: str) -> Any:
    """``fn`` as a function of another name: numba names a cache entry by the function's qualified name
    and line, not by its compile options, so two compilations of one function would share (and
    overwrite) one entry, and the serial kernel could load the parallel one."""
    twin = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__, fn.__closure__)
    twin.__qualname__ = twin.__name__ = name
    twin.__doc__ = fn.__doc__
    return twin


step_rows = numba.njit(cache=True, parallel=True, error_model="numpy")(_named(_step_rows, "_step_rows_parallel"))
step_rows_serial = numba.njit(cache=True, error_model="numpy")(_named(_step_rows, "_step_rows_serial"))
refresh_cache(
    (
        fill_mixtures,
        install_rows,
        install_uniform,
        _install_range,
        load_actions,
        _physics,
        _next_reference,
        _report,
        _step_chunk,
        step_rows,
        step_rows_serial,
    ),
    (*kernel.FORMULA_MODULES, kernel),
    "segway_env_rows",
)


#: Seconds :func:`warm_up` took in this process: compiling, or loading the on-disk cache.
compile_seconds: float | None = None


def warm_up() -> float:
    """Compile (or load from the cache) every kernel once; return and remember the seconds it took."""
    global compile_seconds
    if compile_seconds is not None:
        return compile_seconds
    start = time.perf_counter()
    kernel.warm_up_single()
    _warm_up_rows()
    compile_seconds = time.perf_counter() - start
    return compile_seconds


def _warm_up_rows() -> None:
    """Compile (or load from the cache) every kernel of this module once."""
    from segway_env.config import EnvConfig

    config = EnvConfig()
    c, d = layout.constants(config), layout.start_constants(config)
    cols = int(d[_COLUMNS])
    high = np.ones(6, dtype=np.float32)
    obs, states, z, std = np.zeros((1, 6), dtype=np.float32), np.zeros((4, 1)), np.zeros((1, 4)), np.zeros(4)
    out, state_out = np.zeros((len(layout.ROW_INFO), 1)), np.zeros((1, 4))
    one, mix, zero, flag = np.zeros(1, dtype=np.int64), np.zeros((1, 4, cols)), np.zeros(1), np.zeros(1, np.bool_)
    u = np.full(9 + 5 * cols, 0.5)
    fill_mixtures(u[: 5 * cols], 10.0, 1.5, 0.75, 0.2, 2.0, 2.0, 5.0, 0.5, mix.copy(), one.copy())
    install_rows(
        one, np.zeros((1, 4)), np.ones(1), mix, one + 1, one - 1, states, np.ones(1), one.copy(), flag.copy(),
        np.zeros((1, 0)), mix.copy(), one + 1, one - 1, np.zeros(2), np.zeros((1, 2)), np.zeros((1, 2)), zero, zero,
        z, std, high, obs, c, out, state_out,
    )  # fmt: skip
    install_uniform(
        one, u, d, states, np.ones(1), one.copy(), flag.copy(), np.zeros((1, 0)), mix.copy(), one + 1, one - 1,
        np.zeros(2), np.zeros((1, 2)), np.zeros((1, 2)), zero, zero, z, std, high, obs, c, out, state_out,
    )  # fmt: skip
    for dtype in (np.float32, np.float64):
        load_actions(np.zeros(1, dtype=dtype), np.zeros(1))
    for rows_kernel in (step_rows, step_rows_serial):
        rows_kernel(
            zero, np.ones(1, dtype=np.bool_), states, np.ones(1), zero, one, zero, zero, np.zeros((1, 0)), 0,
            np.zeros(2), one, np.zeros((1, 2)), np.zeros((1, 2)), mix, one + 1, z, std, high, c, 1000, out, obs,
            state_out, zero.copy(), flag.copy(), flag.copy(), flag.copy(), one[:0], u, d, z, flag.copy(), one.copy(),
        )  # fmt: skip
