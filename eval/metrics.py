"""Per-episode metrics and their aggregates over seeds.

Time base: the env evaluates the cost of control period ``k`` at its start (state ``s_k``,
reference ``r_k = r(t_k)``, held force ``F_k``), so the tracking metrics below use the same samples
``k = 0 … K−1``, where ``K`` is the number of periods actually simulated (the terminal period of a
fall is counted). ``max |θ|`` also looks at the final state ``s_K`` (the one that fell).

Tracking cost
-------------

.. math::

    J = \\sum_{k=0}^{K-1} c_k\\,\\Delta t + (N - K)\\,\\Delta t\\,c_{fall},

with ``c_k`` the env's cost rate (:class:`segway_env.CostWeights`, the reward's weights,
undiscounted, read from ``info["cost"]``), ``N`` the planned number of periods and
``c_fall =`` :data:`FALL_COST_RATE` per s charged for the time left after a fall. The env's
one-off ``fall_penalty`` of the *reward* is not part of ``J``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "CVAR_ALPHA",
    "FALL_COST_RATE",
    "METRIC_NAMES",
    "Trajectory",
    "aggregate",
    "bootstrap_indices",
    "episode_metrics",
    "fit_sinusoid",
    "step_metrics",
    "summarize",
    "tracking_cost",
]

FloatArray = NDArray[np.float64]

#: Cost rate (per s) charged for every second an episode did not run because the rider fell.
#: About twice the rate of a rider at the fall angle (0.6 rad), 1 m off the reference, under full
#: force (0.36 + 1 + 4 = 5.4 /s), so a fall always costs more than any way of staying up.
FALL_COST_RATE = 10.0
#: Tail fraction of the conditional value at risk: CVaR is the mean of the worst 20 % of J.
CVAR_ALPHA = 0.2
#: Band of the settling time, as a fraction of the step amplitude.
SETTLING_BAND = 0.02
#: Window at the end of an episode over which the steady-state error is averaged, s.
STEADY_WINDOW = 1.0

#: Every per-episode metric, with its unit (the JSON and CSV use these keys).
METRIC_NAMES: dict[str, str] = {
    "fell": "bool",
    "J": "1 (cost · s)",
    "rmse": "m",
    "iae": "m·s",
    "max_tilt": "rad",
    "rise_time": "s",
    "overshoot": "%",
    "settling_time": "s",
    "steady_state_error": "m",
    "control_energy": "N²·s",
    "peak_force": "N",
    "amplitude_ratio": "1",
    "phase_lag": "deg",
    "tilt_gain": "rad/m",
}


@dataclass(frozen=True)
class Trajectory:
    """What one episode recorded; arrays over control periods.

    Attributes
    ----------
    dt : float
        Control period, s.
    planned_steps : int
        ``N``, the periods the episode would have lasted without a fall.
    time : ndarray, shape (K+1,)
        ``t_k``, s.
    state : ndarray, shape (K+1, 4)
        True ``[x, ẋ, θ, θ̇]`` at ``t_k``.
    reference : ndarray, shape (K+1,)
        ``r(t_k)``, m.
    force : ndarray, shape (K,)
        Applied cart force of period ``k``, N (after clipping, saturation and delay).
    cost_rate : ndarray, shape (K,)
        The env's cost rate of period ``k`` (sum of ``info["cost"]``), 1/s.
    fell : bool
        The episode terminated (fall or track exit) before ``planned_steps``.
    """

    dt: float
    planned_steps: int
    time: FloatArray
    state: FloatArray
    reference: FloatArray
    force: FloatArray
    cost_rate: FloatArray
    fell: bool

    def __post_init__(self) -> None:
        k = self.force.shape[0]
        if self.state.shape != (k + 1, 4) or self.time.shape != (k + 1,) or self.reference.shape != (k + 1,):
            raise ValueError(
                f"Trajectory arrays disagree: force has {k} periods, so time, reference need {k + 1} samples and "
                f"state ({k + 1}, 4); got {self.time.shape}, {self.reference.shape}, {self.state.shape}"
            )
        if self.cost_rate.shape != (k,):
            raise ValueError(f"Trajectory.cost_rate must have shape ({k},), got {self.cost_rate.shape}")
        if k > self.planned_steps:
            raise ValueError(f"Trajectory has {k} periods, more than planned_steps={self.planned_steps}")

    @property
    def steps(self) -> int:
        """``K``, the periods simulated."""
        return int(self.force.shape[0])


def tracking_cost(traj: Trajectory) -> float:
    """``J`` of the module docstring (a fall charged at :data:`FALL_COST_RATE` for the remaining time)."""
    j = float(np.sum(traj.cost_rate) * traj.dt)
    if traj.fell:
        j += (traj.planned_steps - traj.steps) * traj.dt * FALL_COST_RATE
    return j


def step_metrics(time: FloatArray, x: FloatArray, amplitude: float, step_time: float = 0.0) -> dict[str, float]:
    """Rise time (10–90 %), overshoot (%) and 2 % settling time (s) of a step response.

    ``x`` is normalised by ``amplitude`` (``y = x / A``); times are measured from ``step_time``.
    A quantity that is not reached within the record is NaN (never reached 90 %, never settled).

    >>> t = np.linspace(0.0, 10.0, 1001)
    >>> m = step_metrics(t, 1.0 - np.exp(-t), 1.0)
    >>> round(m["rise_time"], 2), round(m["overshoot"], 3), round(m["settling_time"], 2)
    (2.2, 0.0, 3.92)
    """
    if amplitude == 0 or not math.isfinite(amplitude):
        raise ValueError(f"amplitude must be finite and non-zero (m), got {amplitude!r}")
    sel = time >= step_time - 1e-12
    t = time[sel] - step_time
    y = x[sel] / amplitude
    if t.size == 0:
        return {"rise_time": math.nan, "overshoot": math.nan, "settling_time": math.nan}
    above10 = np.flatnonzero(y >= 0.1)
    above90 = np.flatnonzero(y >= 0.9)
    rise = float(t[above90[0]] - t[above10[0]]) if above90.size and above10.size else math.nan
    overshoot = float(max(0.0, np.max(y) - 1.0) * 100.0)
    outside = np.flatnonzero(np.abs(y - 1.0) > SETTLING_BAND)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] + 1 < t.size:
        settling = float(t[outside[-1] + 1])
    else:
        settling = math.nan
    return {"rise_time": rise, "overshoot": overshoot, "settling_time": settling}


def fit_sinusoid(time: FloatArray, y: FloatArray, omega: float) -> tuple[float, float]:
    """Least-squares fit ``y ≈ c + a sin(ωt) + b cos(ωt)``; return amplitude (units of y) and phase (rad).

    The phase ``φ`` is that of ``y ≈ c + R sin(ωt + φ)``, ``R = hypot(a, b)``.

    >>> t = np.linspace(0, 20, 2001)
    >>> R, phi = fit_sinusoid(t, 0.3 + 2.0 * np.sin(1.5 * t - 0.4), 1.5)
    >>> round(R, 6), round(phi, 6)
    (2.0, -0.4)
    """
    if not (math.isfinite(omega) and omega > 0):
        raise ValueError(f"omega must be finite and > 0 rad/s, got {omega!r}")
    basis = np.column_stack([np.ones_like(time), np.sin(omega * time), np.cos(omega * time)])
    (_, a, b), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return float(math.hypot(a, b)), float(math.atan2(b, a))


def _wrap_lag(angle: float) -> float:
    """Wrap a phase lag in degrees to [−90, 270): lags of a low-pass loop run from 0 past 180°."""
    return (angle + 90.0) % 360.0 - 90.0


def episode_metrics(
    traj: Trajectory,
    *,
    step: tuple[float, float] | None = None,
    sine: tuple[float, float] | None = None,
    sine_fit_start: float = 8.0,
) -> dict[str, float | bool]:
    """Every metric of :data:`METRIC_NAMES` for one episode.

    Parameters
    ----------
    traj : Trajectory
        The recorded episode.
    step : (amplitude m, time s) or None
        For a step reference: rise time, overshoot and settling time (NaN after a fall) and the
        steady-state error ``|mean(x − r)|`` over the last :data:`STEADY_WINDOW` s. ``None`` for
        other references (NaN). A zero amplitude (hold ``r = 0``) gives only the steady-state error.
    sine : (amplitude m, omega rad/s) or None
        For a sinusoidal reference: ``amplitude_ratio`` ``|x|/|r|``, ``phase_lag`` (deg, > 0 when
        ``x`` lags ``r``, wrapped to [−90°, 270°)) and ``tilt_gain`` ``|θ|/|r|`` (rad/m), fitted over
        ``t ≥ sine_fit_start`` (NaN after a fall or with fewer than 2 s of record there).
    sine_fit_start : float
        Start of the fitting window, s.
    """
    k = traj.steps
    x = traj.state[:, 0]
    err = x[:k] - traj.reference[:k]
    nan = math.nan
    out: dict[str, float | bool] = {
        "fell": bool(traj.fell),
        "J": tracking_cost(traj),
        "rmse": float(np.sqrt(np.mean(err**2))) if k else nan,
        "iae": float(np.sum(np.abs(err)) * traj.dt),
        "max_tilt": float(np.max(np.abs(traj.state[:, 2]))),
        "rise_time": nan,
        "overshoot": nan,
        "settling_time": nan,
        "steady_state_error": nan,
        "control_energy": float(np.sum(traj.force**2) * traj.dt),
        "peak_force": float(np.max(np.abs(traj.force))) if k else 0.0,
        "amplitude_ratio": nan,
        "phase_lag": nan,
        "tilt_gain": nan,
    }
    if step is not None and not traj.fell:
        amplitude, t_step = step
        if amplitude != 0:
            out.update(step_metrics(traj.time, x, amplitude, t_step))
        last = traj.time >= traj.time[-1] - STEADY_WINDOW + 1e-12
        out["steady_state_error"] = float(abs(np.mean(x[last] - traj.reference[last])))
    if sine is not None and not traj.fell:
        amplitude, omega = sine
        window = traj.time >= sine_fit_start
        if np.count_nonzero(window) * traj.dt >= 2.0 and amplitude != 0:
            rx, phx = fit_sinusoid(traj.time[window], x[window], omega)
            rr, phr = fit_sinusoid(traj.time[window], traj.reference[window], omega)
            rth, _ = fit_sinusoid(traj.time[window], traj.state[window, 2], omega)
            out["amplitude_ratio"] = rx / rr
            out["phase_lag"] = _wrap_lag(math.degrees(phr - phx))
            out["tilt_gain"] = rth / rr
    return out


def bootstrap_indices(n: int, n_boot: int, rng: np.random.Generator) -> NDArray[np.intp]:
    """``(n_boot, n)`` indices drawn with replacement: one bootstrap resample of ``n`` episodes per row."""
    if n < 1:
        raise ValueError(f"bootstrap needs n >= 1 episodes, got {n}")
    return rng.integers(0, n, size=(n_boot, n))


def aggregate(values: Sequence[float] | FloatArray, indices: NDArray[np.intp] | None = None) -> dict[str, float]:
    """Mean, spread (sample std), worst (max), CVaR₀.₂ (mean of the worst 20 %) and a 95 % bootstrap CI.

    ``values`` are per-episode costs (lower is better). ``indices`` are bootstrap resamples from
    :func:`bootstrap_indices` (percentile interval of the mean); without them the interval is NaN.
    NaN values (metric undefined for an episode) are dropped first; all-NaN gives NaN everywhere.

    >>> a = aggregate([1.0, 2.0, 3.0, 10.0, 4.0])
    >>> a["mean"], a["worst"], a["cvar"]
    (4.0, 10.0, 10.0)
    """
    v = np.asarray(values, dtype=np.float64)
    keep = np.isfinite(v)
    nan = math.nan
    if not np.any(keep):
        return {"mean": nan, "std": nan, "worst": nan, "cvar": nan, "ci_low": nan, "ci_high": nan, "n": 0.0}
    f = v[keep]
    tail = max(1, math.ceil(CVAR_ALPHA * f.size))
    out = {
        "mean": float(np.mean(f)),
        "std": float(np.std(f, ddof=1)) if f.size > 1 else 0.0,
        "worst": float(np.max(f)),
        "cvar": float(np.mean(np.sort(f)[-tail:])),
        "ci_low": nan,
        "ci_high": nan,
        "n": float(f.size),
    }
    if indices is not None and np.all(keep):
        means = np.mean(v[indices], axis=1)
        out["ci_low"], out["ci_high"] = (float(q) for q in np.percentile(means, [2.5, 97.5]))
    return out


def summarize(rows: Sequence[Mapping[str, float | bool]], indices: NDArray[np.intp] | None) -> dict[str, object]:
    """:func:`aggregate` of every metric over a scenario's episodes, plus the episode count and fall rate.

    "Worst" is the largest value: every metric is lower-is-better except the sine fits
    (``amplitude_ratio``, ``phase_lag``, ``tilt_gain``), whose largest value is reported as is.
    Episodes where a metric is undefined (NaN) are left out of its aggregate (``n`` counts the rest,
    and the bootstrap interval is only given when no episode was left out).
    """
    out: dict[str, object] = {"episodes": len(rows), "fall_rate": float(np.mean([bool(r["fell"]) for r in rows]))}
    for name in METRIC_NAMES:
        if name != "fell":
            out[name] = aggregate([float(r[name]) for r in rows], indices)
    return out
