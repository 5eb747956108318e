r"""Frequency analysis of every agent across the rider-mass grid (paper §6.1, Figs. 17–18).

Closed loop
-----------
The plant is the env's upright linearisation ``(A, B) = linearize(params.with_rider_mass(m))``
(:func:`segway_env.dynamics.linearize`) driven by the normalised action, ``F = max_force · a``,
observed as the env does (the full state for ``Segway-v0``, ``C s`` with the paper's Eq. 13
``C`` for ``SegwayMeasured-v0``; sensor noise plays no part in a transfer function). The
controller is the agent's sampled-data controller (:func:`eval.linearise.controller_of`):
every agent acts once per control period, so every one (LQR, Kalman-LQR, PID, MRAC frozen at its
initial gains, learned policies linearised at their own equilibrium) is analysed in discrete
time at ``dt`` against the plant discretised by zero-order hold — a continuous analysis of a
controller sampled at 100 Hz ignores the hold's half-period delay and overstates its phase margin.
The two are joined with :func:`control.interconnect`; the reference
enters as the observation's ``r`` and ``ṙ``.

Reference transfer functions
----------------------------
``T_x(s)`` and ``T_θ(s)`` map ``r`` to the cart position and to the tilt with ``ṙ = dr/dt``. With the
closed loop ``(A, [B_r, B_ṙ], C, [D_r, 0])`` this is ``C(sI−A)⁻¹(B_r + s B_ṙ) + D_r``, realised
exactly as ``(A, B_r + A B_ṙ, C, D_r + C B_ṙ)`` in continuous time. In discrete time the rate is the
backward difference ``ṙ_k = (r_k − r_{k−1})/dt``, i.e. ``T = T_r + T_ṙ (z − 1)/(dt z)``, which
matches ``jω`` within 1 % below 6 rad/s at ``dt = 0.01`` s.

``T_x`` is the paper's Eq. 56 ``G(s)`` for the cart (with the agent's own controller in place of
``A_m = A − BK``, ``B_m = B K_r``) and ``‖T‖∞`` its Eq. 57 norm. Eq. 57's claim ``‖T‖∞ < 1``
cannot hold for a loop with zero steady-state error (``|T_x(0)| = 1``) and is not assumed here.
``‖T‖∞`` is :func:`control.norm` (``method="scipy"``); the bandwidth is the first frequency at which
``|T_x|`` falls 3 dB below its DC gain (read off a 600-point log grid and interpolated). That
number says little about tracking when the loop has a direct ``ṙ`` path (``|T_x|`` of the LQR with
the ``ṙ`` feed-forward peaks above 1 and stays up to tens of rad/s); the **tracking bandwidth** is
the first frequency at which the tracking error ``|1 − T_x|`` rises to 1/√2, and the **tracking
limit** the one at which it reaches 1 (above it, following a sinusoid costs more position error than
ignoring it; the ``sine`` scenario's frequencies lie below it, :mod:`eval.scenarios`). An
unstable closed loop (an extreme mass) is reported as ``stable: false`` with no norm, bandwidth or
margins: those numbers would be meaningless.

Margins at the plant input (read them with the Nyquist criterion)
----------------------------------------------------------------
The loop is broken at the action: ``L = −K_y P`` with ``r = 0``, ``K_y`` the controller's
columns on the measured part of the observation, so that the closed loop is ``L/(1+L)``
in python-control's negative-feedback convention. The plant is open-loop **unstable** (one pole at
+7.6 rad/s), so the closed loop is stable only if the Nyquist curve of ``L`` encircles −1
counter-clockwise once per unstable open-loop pole; :func:`control.nyquist_response` gives that
count and we report it beside the closed-loop eigenvalue check. The eigenvalues are authoritative:
the count is numerical (the contour is indented around the plant's pole at ``s = 0`` / ``z = 1``
and around controller poles close to it), so a count that disagrees with them is flagged
``nyquist_consistent: false`` rather than trusted. For such a loop the classical margins read
differently:

- **gain margins** come as an interval ``(gm_lower, gm_upper)`` of loop-gain factors that keep the
  loop stable, from all real-axis crossings found by :func:`control.stability_margins`
  (``returnall=True``) on a dense 1500-point response of ``L`` (its polynomial method returns
  spurious crossovers for these discrete loops):
  ``gm_lower > 0`` is how far the gain may *drop* (an LQR has ``gm_upper = ∞`` and a
  ``gm_lower`` below 1);
- **phase margin** is the smallest ``|∠L(jω_c) + 180°|`` over all gain crossovers ``ω_c``, lead or lag
  (a crossing at ``−223°`` is 43° from instability although ``stability_margins`` prints ``−43``);
- **disk margin** is :func:`control.disk_margins` with skew 0 (balanced sensitivity) on the same
  grid: ``α`` and the symmetric gain (dB) and phase (deg) variations it guarantees together.

Learned agents
--------------
An agent without ``as_statespace`` is linearised at its own equilibrium by central finite
differences of ``predict(deterministic=True)`` (:mod:`eval.linearise`): ``D = ∂a/∂obs`` with a
step of 1e-3 in each observation, a static discrete controller. The policy's bias (its force at
observation 0) and the cart offset at which it commands zero force are reported beside the
margins. This is valid for stateless policies only; a policy whose ``predict`` returns a
recurrent state gets "n/a". The empirical sinusoid response of the ``sine`` scenario
(:mod:`eval.metrics`) is shown beside the linear curves for every agent.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

import segway_env
from baselines import linear_plant
from eval.linearise import OBS_NAMES as _OBS_NAMES
from eval.linearise import controller_of, linearise_policy
from eval.registry import ENV_IDS, agent_env_id, agent_name
from eval.scenarios import MASS_GRID, TRAINING_RANGE
from segway_env import SegwayParams

__all__ = [
    "FREQUENCIES",
    "FrequencyReport",
    "MassPoint",
    "analyse_agent",
    "closed_loop",
    "controller_of",
    "hinf_norm",
    "linearise_policy",
    "reference_transfer",
]

FloatArray = NDArray[np.float64]

#: Frequency grid of the Bode curves and margins, rad/s (up to just below π/dt for dt = 0.01 s).
FREQUENCIES: FloatArray = np.logspace(-2, math.log10(0.98 * math.pi / segway_env.DT), 600)
#: Action normalisation of the registered envs, N per unit action.
MAX_FORCE = 500.0


def _is_discrete(sys: control.StateSpace) -> bool:
    return sys.dt is not None and sys.dt is not True and float(sys.dt) > 0


def _plant(rider_mass: float, params: SegwayParams, dt: float | None) -> control.StateSpace:
    return linear_plant(params.with_rider_mass(rider_mass), MAX_FORCE, dt)


def _named_controller(controller: control.StateSpace, observe: str) -> control.StateSpace:
    dt = controller.dt if _is_discrete(controller) else None
    kw: dict[str, Any] = {} if dt is None else {"dt": dt}
    names = _OBS_NAMES[observe]
    return control.ss(controller.A, controller.B, controller.C, controller.D, inputs=names, outputs=["a"], **kw)


def closed_loop(
    controller: control.StateSpace, observe: str, rider_mass: float, params: SegwayParams | None = None
) -> control.StateSpace:
    """Closed loop from ``(r, ṙ)`` to ``(x, θ)`` at ``rider_mass`` kg (ZOH plant if the controller is discrete)."""
    params = params or SegwayParams()
    k = _named_controller(controller, observe)
    dt = float(k.dt) if _is_discrete(k) else None
    plant = _plant(rider_mass, params, dt)
    cl = control.interconnect([plant, k], inplist=["r", "r_dot"], outlist=["x", "theta"], check_unused=False)
    return control.ss(cl.A, cl.B, cl.C, cl.D, cl.dt)


def reference_transfer(cl: control.StateSpace) -> control.StateSpace:
    """``T`` from ``r`` (with ``ṙ = dr/dt``) to ``(x, θ)``; see the module docstring for the realisation."""
    a, b, c, d = (np.asarray(m, dtype=np.float64) for m in (cl.A, cl.B, cl.C, cl.D))
    if _is_discrete(cl):
        dt = float(cl.dt)
        deriv = control.ss(np.zeros((1, 1)), np.ones((1, 1)), -np.ones((1, 1)) / dt, np.ones((1, 1)) / dt, dt)
        return control.ss(cl[:, 0]) + control.ss(cl[:, 1]) * deriv
    if np.any(d[:, 1] != 0):
        raise ValueError("the closed loop has a direct feedthrough from ṙ to the outputs; cannot realise s·T_ṙ")
    return control.ss(a, b[:, [0]] + a @ b[:, [1]], c, d[:, [0]] + c @ b[:, [1]])


def _loop(controller: control.StateSpace, observe: str, rider_mass: float, params: SegwayParams) -> control.StateSpace:
    k = _named_controller(controller, observe)
    dt = float(k.dt) if _is_discrete(k) else None
    plant = _plant(rider_mass, params, dt)
    meas = [0, 1, 2, 3] if observe == "state" else [4, 5]  # the state, or y = C s (paper Eq. 13)
    k_y = control.ss(k.A, k.B[:, : len(meas)], k.C, k.D[:, : len(meas)], k.dt)
    p_y = control.ss(plant.A, plant.B, plant.C[meas, :], plant.D[meas, :], plant.dt)
    return -(k_y * p_y)


def hinf_norm(sys: control.StateSpace) -> float:
    """``‖sys‖∞`` by :func:`control.norm` (``method="scipy"``), for discrete systems with poles at ``z = 0`` too.

    python-control 0.10 maps a discrete system to the s-plane by the inverse bilinear transform
    (which leaves ``‖·‖∞`` unchanged) but refuses poles at ``z = 0`` without slycot, although the
    map is regular there. The backward-difference rate of :func:`reference_transfer` puts a pole
    at ``z = 0``, so we apply the same map here and hand the continuous system to ``control.norm``.
    """
    a, b, c, d = (np.asarray(m, dtype=np.float64) for m in (sys.A, sys.B, sys.C, sys.D))
    if not np.any(d):
        # A transfer that vanishes (a controller that ignores r: its states never see the input) makes
        # the Hamiltonian bisection of control.norm overflow; its norm is its (zero) peak.
        peak = float(np.max(np.abs(np.asarray(control.frequency_response(sys, FREQUENCIES).complex))))
        if peak < 1e-9:
            return peak
    if not _is_discrete(sys):
        return float(control.norm(sys, "inf", method="scipy"))
    eye = np.eye(a.shape[0])
    if np.any(np.isclose(np.abs(np.linalg.eigvals(a)), 1.0)):
        return math.inf
    inv = np.linalg.inv(a + eye)
    cont = control.ss(2 * (a - eye) @ inv, 2 * inv @ b, 2 * c @ inv, d - c @ inv @ b)
    return float(control.norm(cont, "inf", method="scipy"))


def _bandwidth(omega: FloatArray, mag: FloatArray, dc: float) -> float:
    if not (math.isfinite(dc) and dc > 0):
        return math.nan
    below = np.flatnonzero(mag < dc / math.sqrt(2))
    if below.size == 0:
        return math.nan
    i = int(below[0])
    if i == 0:
        return float(omega[0])
    lo, hi = np.log10(mag[i - 1]), np.log10(mag[i])
    target = math.log10(dc / math.sqrt(2))
    frac = (lo - target) / (lo - hi) if lo != hi else 0.0
    return float(10 ** (np.log10(omega[i - 1]) + frac * (np.log10(omega[i]) - np.log10(omega[i - 1]))))


def _first_rise(omega: FloatArray, mag: FloatArray, level: float) -> float:
    """First frequency at which ``mag`` (rising from low frequency) reaches ``level``, log-interpolated."""
    above = np.flatnonzero(mag >= level)
    if above.size == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(omega[0])
    lo, hi = np.log10(max(mag[i - 1], 1e-300)), np.log10(mag[i])
    target = math.log10(level)
    frac = (target - lo) / (hi - lo) if hi != lo else 0.0
    return float(10 ** (np.log10(omega[i - 1]) + frac * (np.log10(omega[i]) - np.log10(omega[i - 1]))))


@dataclass
class MassPoint:
    """The frequency view of one agent at one rider mass."""

    rider_mass: float
    in_training_range: bool
    stable: bool
    hinf_x: float | None = None
    hinf_theta: float | None = None
    bandwidth: float | None = None
    tracking_bandwidth: float | None = None
    tracking_limit: float | None = None
    gm_lower: float | None = None
    gm_upper: float | None = None
    phase_margin: float | None = None
    disk_margin: float | None = None
    disk_gain_margin_db: float | None = None
    disk_phase_margin: float | None = None
    nyquist_encirclements: int | None = None
    open_loop_unstable_poles: int | None = None
    nyquist_consistent: bool | None = None
    magnitude_x: FloatArray | None = field(default=None, repr=False)
    phase_x: FloatArray | None = field(default=None, repr=False)
    magnitude_theta: FloatArray | None = field(default=None, repr=False)
    phase_theta: FloatArray | None = field(default=None, repr=False)

    def summary(self) -> dict[str, Any]:
        """JSON-ready scalars (curves excluded); absent numbers are ``None``."""
        keys = [
            "rider_mass",
            "in_training_range",
            "stable",
            "hinf_x",
            "hinf_theta",
            "bandwidth",
            "tracking_bandwidth",
            "tracking_limit",
            "gm_lower",
            "gm_upper",
            "phase_margin",
            "disk_margin",
            "disk_gain_margin_db",
            "disk_phase_margin",
            "nyquist_encirclements",
            "open_loop_unstable_poles",
            "nyquist_consistent",
        ]
        out: dict[str, Any] = {}
        for k in keys:
            v = getattr(self, k)
            out[k] = None if isinstance(v, float) and not math.isfinite(v) else v
        return out


@dataclass
class FrequencyReport:
    """The frequency analysis of one agent over the mass grid."""

    agent: str
    source: str
    discrete: bool
    points: list[MassPoint]
    omega: FloatArray = field(repr=False, default_factory=lambda: FREQUENCIES.copy())
    bias_force: float | None = None
    equilibrium_offset: float | None = None

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary: source of the controller, policy bias and equilibrium, one entry per mass."""
        return {
            "source": self.source,
            "discrete": self.discrete,
            "bias_force_N": self.bias_force,
            "equilibrium_offset_m": self.equilibrium_offset,
            "masses": [p.summary() for p in self.points],
        }


def _margins(loop: control.StateSpace, point: MassPoint, omega: FloatArray) -> None:
    # Margins from a dense frequency response (the (mag, phase, omega) form of stability_margins):
    # its polynomial method returns spurious crossovers for these discrete loops, and its "frd"
    # method fails on some continuous ones (python-control 0.10.2).
    top = 0.999 * math.pi / float(loop.dt) if _is_discrete(loop) else 1e3
    dense = np.logspace(-3, math.log10(top), 1500)
    resp = np.asarray(control.frequency_response(loop, dense).complex).ravel()
    gm, pm, _, _, _, _ = control.stability_margins((np.abs(resp), np.degrees(np.angle(resp)), dense), returnall=True)
    gms = np.atleast_1d(np.asarray(gm, dtype=np.float64))
    gms = gms[np.isfinite(gms) & (gms > 0)]
    lower = gms[gms < 1.0]
    upper = gms[gms > 1.0]
    point.gm_lower = float(np.max(lower)) if lower.size else 0.0
    point.gm_upper = float(np.min(upper)) if upper.size else math.inf
    pms = np.atleast_1d(np.asarray(pm, dtype=np.float64))
    pms = pms[np.isfinite(pms)]
    point.phase_margin = float(np.min(np.abs((pms + 180.0) % 360.0 - 180.0))) if pms.size else math.inf
    dm, dgm, dpm = control.disk_margins(loop, omega, skew=0.0)
    point.disk_margin = float(dm)
    point.disk_gain_margin_db = float(dgm)
    point.disk_phase_margin = float(dpm)
    point.nyquist_encirclements = int(control.nyquist_response(loop, warn_encirclements=False).count)
    poles = control.poles(loop)
    unstable = np.abs(poles) > 1.0 + 1e-9 if _is_discrete(loop) else poles.real > 1e-9
    point.open_loop_unstable_poles = int(np.count_nonzero(unstable))
    point.nyquist_consistent = point.nyquist_encirclements == -point.open_loop_unstable_poles


def analyse_agent(
    agent: Any,
    masses: Sequence[float] = MASS_GRID,
    params: SegwayParams | None = None,
    omega: FloatArray | None = None,
) -> FrequencyReport:
    """Closed-loop ``T_x``, ``T_θ``, ``‖T‖∞``, bandwidth and margins of ``agent`` at each mass (kg)."""
    params = params or SegwayParams()
    omega = FREQUENCIES if omega is None else np.asarray(omega, dtype=np.float64)
    observe = ENV_IDS[agent_env_id(agent)]
    controller, lin = controller_of(agent)
    name = agent_name(agent)
    if controller is None:
        return FrequencyReport(name, lin.source, False, [], omega)
    discrete = _is_discrete(controller)
    points = []
    for m in masses:
        cl = closed_loop(controller, observe, m, params)
        poles = control.poles(cl)
        stable = bool(np.all(np.abs(poles) < 1.0 - 1e-12) if discrete else np.all(poles.real < -1e-12))
        point = MassPoint(float(m), TRAINING_RANGE.contains(m), stable)
        t = reference_transfer(cl)
        resp = control.frequency_response(t, omega)
        mag = np.asarray(resp.magnitude, dtype=np.float64)
        ph = np.degrees(np.unwrap(np.asarray(resp.phase, dtype=np.float64), axis=-1))
        # One branch for every agent: the lowest-frequency phase in [−270°, 90°) (so ±180° reads −180°).
        ph -= 360.0 * np.floor((ph[..., :1] + 270.0) / 360.0)
        point.magnitude_x, point.magnitude_theta = mag[0, 0], mag[1, 0]
        point.phase_x, point.phase_theta = ph[0, 0], ph[1, 0]
        if stable:
            point.hinf_x = hinf_norm(t[0, 0])
            point.hinf_theta = hinf_norm(t[1, 0])
            dc = float(np.abs(np.asarray(control.dcgain(t[0, 0]))))
            point.bandwidth = _bandwidth(omega, point.magnitude_x, dc)
            err = np.abs(1.0 - np.asarray(resp.complex, dtype=np.complex128)[0, 0])
            point.tracking_bandwidth = _first_rise(omega, err, 1.0 / math.sqrt(2.0))
            point.tracking_limit = _first_rise(omega, err, 1.0)
            _margins(_loop(controller, observe, m, params), point, omega)
        points.append(point)
    return FrequencyReport(name, lin.source, discrete, points, omega, lin.bias_force, lin.equilibrium_offset)
