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
kernel). :func:`step_single` is the single env's step; the vector env's step, which lays rows
out for speed, is :mod:`segway_env.kernel_rows`. The single env and every row of the vector env
run the same compiled arithmetic without fused multiply-adds, so they agree bit for bit
(``tests/segway_env/test_kernel.py``, ``tests/segway_env/test_vector.py``); numpy's evaluation
of the same functions (:func:`~segway_env.dynamics.rk4_step`,
:meth:`~segway_env.CostWeights.terms`, a :class:`~segway_env.references.MixtureReference`)
gives the same bits as well.

Compiled functions are cached on disk (``cache=True``): the first import on a machine compiles
them (:data:`segway_env.kernel_rows.compile_seconds` measures it), later imports load them. numba keys
its cache on a function's own file only; :func:`refresh_cache` drops the cache when a module it
compiled in has changed since it was written, so editing a formula never runs stale code.
Threads: see :mod:`segway_env.threads`.
"""

from __future__ import annotations

import hashlib
import math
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
    "FORMULA_MODULES",
    "mixture_table",
    "observe_single",
    "period",
    "refresh_cache",
    "rk4_row",
    "step_single",
    "warm_up_single",
]

#: The formulas' modules: the compiled code depends on them (and on this file).
FORMULA_MODULES = (trig, dynamics, cost, rules, references, layout)
for _formula in (sincos, _accelerations, rk4_stages, cost_rates, period_reward, applied_force, delayed, fallen):
    register_jitable(inline="always", error_model="numpy")(_formula)
register_jitable(inline="always", error_model="numpy")(mixture_value)

# Division by zero gives inf/NaN as in numpy (no Python exception path, which keeps loops vectorisable).
_inline = numba.njit(inline="always", error_model="numpy")
_compiled = numba.njit(cache=True, error_model="numpy")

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
        obs[oi, 0] = _clipped(x + noise[zi, 0] * std[0], high[0])
        obs[oi, 1] = _clipped(v + noise[zi, 1] * std[1], high[1])
        obs[oi, 2] = _clipped(th + noise[zi, 2] * std[2], high[2])
        obs[oi, 3] = _clipped(w + noise[zi, 3] * std[3], high[3])
    else:
        obs[oi, 0] = _clipped(x + noise[zi, 0] * std[0], high[0])
        obs[oi, 1] = _clipped(th + noise[zi, 1] * std[1], high[1])
    obs[oi, d] = _clipped(r, high[d])
    obs[oi, d + 1] = _clipped(rd, high[d + 1])


@_inline
def _clipped(value: float, high: Any) -> Any:
    """``value`` as float32, clipped to ``±high`` (float32): computed before it is stored (no store, then load)."""
    f = np.float32(value)
    return min(max(f, -high), high)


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


def refresh_cache(dispatchers: tuple[Any, ...], modules: tuple[Any, ...], name: str) -> None:
    """Drop the on-disk cache of ``dispatchers`` if one of ``modules`` changed since it was written.

    numba invalidates a cached function when its own file changes, not when a function it
    compiled in from another module does; a digest of those modules' sources, kept beside the
    cache as ``<name>.sha256``, closes that gap.
    """
    digest = hashlib.sha256(b"".join(Path(m.__file__ or "").read_bytes() for m in modules)).hexdigest()
    try:
        locator = dispatchers[0]._cache._cache_path
        stamp = Path(locator) / f"{name}.sha256"
        if stamp.exists() and stamp.read_text(encoding="utf-8") == digest:
            return
        for dispatcher in dispatchers:
            dispatcher._cache.flush()
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest, encoding="utf-8")
    except (AttributeError, OSError):  # pragma: no cover - another numba, or a read-only cache
        return


refresh_cache((mixture_table, step_single, observe_single), FORMULA_MODULES, "segway_env_formulas")


def warm_up_single() -> None:
    """Compile (or load from the cache) the single env's kernels once (:func:`segway_env.kernel_rows.warm_up` calls it)."""
    from segway_env.config import EnvConfig

    c = layout.constants(EnvConfig())
    high = np.ones(6, dtype=np.float32)
    obs, states, z, std = np.zeros((1, 6), dtype=np.float32), np.zeros((4, 1)), np.zeros((1, 4)), np.zeros(4)
    out = np.zeros((len(layout.OUTPUTS), 1))
    step_single(
        0.0, states[:, 0].copy(), 0.0, 0.0, 0.0, 0.0, 0.0, 100.0, c, np.zeros(0), 0, z[0], std, high, out[:, 0], obs[0]
    )
    observe_single(np.zeros(4), z[0], std, 0.0, 0.0, high, obs[0])
    mixture_table(np.zeros(2), np.zeros((4, 1)), 1)
