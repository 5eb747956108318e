r"""Equations of motion of the Segway with a rider: the only place they live.

Model (paper §2, corrected; docs/model.md)
------------------------------------------
A cart of mass ``M`` moves on a horizontal line at position ``x`` (m, + forward) under a
horizontal force ``F`` (N) and viscous friction ``b ẋ``. The rider is a rigid rod of mass ``m``,
inertia ``I`` about its centre of mass, pivoting on the cart; its tilt ``θ`` is measured from the
upright, positive leaning forward (towards +x), so the rider's centre of mass is at
``(x + l sin θ, l cos θ)``. State ``s = [x, ẋ, θ, θ̇]``.

With kinetic and potential energy (paper Eqs. 1–2)

.. math::

    T = \tfrac12 M\dot x^2 + \tfrac12 m(\dot x^2 + 2l\dot x\dot\theta\cos\theta + l^2\dot\theta^2)
        + \tfrac12 I\dot\theta^2, \qquad U = m g l\cos\theta,

the Euler–Lagrange equations with the friction force and a horizontal push ``P`` applied at the
rider's centre of mass (generalised forces ``P`` on ``x`` and ``P l cos θ`` on ``θ``) are

.. math::

    (M + m)\ddot x + m l\cos\theta\,\ddot\theta - m l\sin\theta\,\dot\theta^2 + b\dot x = F + P

    m l\cos\theta\,\ddot x + (I + m l^2)\ddot\theta - m g l\sin\theta = P l\cos\theta

and the 2×2 mass matrix is solved for ``(ẍ, θ̈)`` at every evaluation (its determinant
``(M + m)(I + m l²) − m² l² cos² θ ≥ I(M + m) + M m l² > 0`` never vanishes).

Linearised at the upright ``s = 0`` with ``D = I(M + m) + M m l²`` (paper Eq. 12, corrected):

.. math::

    A = \begin{bmatrix} 0 & 1 & 0 & 0\\ 0 & -(I+ml^2)b/D & -m^2gl^2/D & 0\\
        0 & 0 & 0 & 1\\ 0 & mlb/D & (M+m)mgl/D & 0 \end{bmatrix},\qquad
    B = \begin{bmatrix} 0\\ (I+ml^2)/D\\ 0\\ -ml/D \end{bmatrix}.

Table 1 values give eigenvalues ``{0, −0.00227, −7.6197, +7.5990}`` and
``B = [0, 0.092101, 0, −0.053712]ᵀ``: a forward force tilts the rider backwards.

Errata of the paper (not copied here)
-------------------------------------
1. Eq. 3 drops the ``½ I θ̇²`` term of Eq. 1, yet Eq. 6 uses ``I`` again.
2. Eq. 6 has ``+mgl sin θ`` in the θ-equation: that is the *hanging* pendulum for θ measured from
   the upright. The correct sign is ``−mgl sin θ``; the substitution ``θ = π + φ`` of Eqs. 8–9
   belongs to a convention with θ measured from the downward position.
3. Eq. 12 shifts rows 2 and 4 one column to the left (friction under ``x``, gravity under ``ẋ``).
4. The numbers of Eqs. 17 and 19 are not from Table 1: they follow from ``M = 30, m = 50, b = 0.22``
   (``l, I, g`` as Table 1) with θ positive the other way (signs of ``A₂₃``, ``A₄₂``, ``B₄``
   flipped). ``tests/segway_env/test_dynamics.py`` rebuilds both matrices from those values.
5. Eq. 16 writes the controllability matrix ``[B A²B …]``, missing ``AB``.
6. Fig. 5's divergence "from 9 s onwards" is not this model: with the unstable pole at
   +7.6 rad/s an impulse diverges within about a second.

Conventions
-----------
``segway_rhs(t, x, u, params)`` uses python-control's argument order so ``control.nlsys`` can wrap
it. ``u[..., 0]`` is the cart force ``F`` (N); an optional ``u[..., 1]`` is the push ``P`` (N) at
the rider's centre of mass. Every function accepts one state ``(4,)`` or a batch ``(n, 4)``;
parameters may be a :class:`SegwayParams` or a mapping whose values broadcast over the batch (for
example a per-row rider mass).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from segway_env.params import SegwayParams
from segway_env.trig import sincos

__all__ = [
    "OUTPUT_MATRIX",
    "ParamsLike",
    "energy",
    "linearize",
    "rk4_stages",
    "rk4_step",
    "segway_rhs",
]

FloatArray = NDArray[np.float64]
ParamsLike = SegwayParams | Mapping[str, "float | ArrayLike"] | None

#: Paper Eq. 13: the measured outputs are the cart position ``x`` and the tilt ``θ``.
OUTPUT_MATRIX: FloatArray = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
OUTPUT_MATRIX.setflags(write=False)

_FIELDS = ("M", "m", "b", "l", "I", "g")


def _unpack(params: ParamsLike) -> tuple[FloatArray | float, ...]:
    """Return ``(M, m, b, l, I, g)``; a mapping may omit fields (Table 1 defaults) or hold arrays."""
    if params is None:
        params = SegwayParams()
    if isinstance(params, SegwayParams):
        return params.M, params.m, params.b, params.l, params.I, params.g
    unknown = set(params) - set(_FIELDS)
    if unknown:
        raise ValueError(f"params has unknown keys {sorted(unknown)}; allowed keys are {list(_FIELDS)}")
    defaults = SegwayParams()
    return tuple(np.asarray(params[k], dtype=np.float64) if k in params else getattr(defaults, k) for k in _FIELDS)


def _split_input(u: ArrayLike, batch_shape: tuple[int, ...]) -> tuple[FloatArray, FloatArray]:
    """Return ``(F, P)`` broadcast to ``batch_shape`` from a scalar, ``(k,)`` or ``(n, k)`` input."""
    ua = np.asarray(u, dtype=np.float64)
    if ua.ndim == 0 or (ua.ndim == len(batch_shape) and ua.shape == batch_shape):
        return np.broadcast_to(ua, batch_shape), np.zeros(batch_shape)
    k = ua.shape[-1]
    if k not in (1, 2):
        raise ValueError(
            f"u must hold [F] or [F, P] in its last axis, got shape {ua.shape}; "
            "pass the cart force in N, optionally followed by the push on the rider in N"
        )
    force = np.broadcast_to(ua[..., 0], batch_shape)
    push = np.broadcast_to(ua[..., 1], batch_shape) if k == 2 else np.zeros(batch_shape)
    return force, push


def _accelerations(
    xdot: Any,
    sin: Any,
    cos: Any,
    omega: Any,
    force: Any,
    push: Any,
    M: Any,
    m: Any,
    b: Any,
    length: Any,
    inertia: Any,
    g: Any,
) -> tuple[Any, Any]:
    """``(ẍ, θ̈)``: the Euler–Lagrange equations solved for the accelerations (module docstring).

    The one place the equations of motion are written. Only ``+ − × ÷`` are used, so the same
    code runs on arrays (:func:`segway_rhs`, interpreted by numpy) and on floats (compiled by
    numba in :mod:`segway_env.kernel`, the step of every env), with the same IEEE results for the
    same inputs; ``sin θ`` and ``cos θ`` come in as arguments (:func:`segway_env.trig.sincos`).
    """
    a11 = M + m
    a12 = m * length * cos
    a22 = inertia + m * length * length
    f1 = force + push - b * xdot + m * length * sin * omega * omega
    f2 = m * g * length * sin + push * length * cos
    det = a11 * a22 - a12 * a12
    return (a22 * f1 - a12 * f2) / det, (a11 * f2 - a12 * f1) / det


def segway_rhs(t: float, x: ArrayLike, u: ArrayLike, params: ParamsLike = None) -> FloatArray:
    """State derivative ``ṡ = f(s, u)`` of the nonlinear model (docs/model.md, corrected paper Eq. 6).

    Parameters
    ----------
    t : float
        Time in s (unused: the model is time-invariant; kept for python-control).
    x : array_like, shape (4,) or (n, 4)
        State ``[x (m), ẋ (m/s), θ (rad), θ̇ (rad/s)]``.
    u : array_like, scalar, shape (k,) or (n, k), k in {1, 2}
        Cart force ``F`` in N, optionally followed by a push ``P`` in N at the rider's centre of mass.
    params : SegwayParams or mapping, optional
        Physical parameters; Table 1 if omitted. Mapping values may be arrays of shape (n,).

    Returns
    -------
    ndarray, same shape as ``x``
        ``[ẋ, ẍ, θ̇, θ̈]``.
    """
    del t
    s = np.asarray(x, dtype=np.float64)
    if s.shape[-1:] != (4,) or s.ndim > 2:
        raise ValueError(f"x must have shape (4,) or (n, 4), got {s.shape}")
    M, m, b, length, inertia, g = _unpack(params)
    xdot, theta, omega = s[..., 1], s[..., 2], s[..., 3]
    force, push = _split_input(u, s.shape[:-1])
    sin, cos = sincos(theta)
    xddot, thddot = _accelerations(xdot, sin, cos, omega, force, push, M, m, b, length, inertia, g)
    return np.stack(np.broadcast_arrays(xdot, xddot, omega, thddot), axis=-1)


def rk4_stages(
    x: Any, v: Any, th: Any, w: Any, force: Any, push: Any, h: Any,
    M: Any, m: Any, b: Any, length: Any, inertia: Any, g: Any,
) -> tuple[Any, Any, Any, Any]:  # fmt: skip
    """One classical RK4 step of ``h`` s from ``(x, ẋ, θ, θ̇)`` with ``force``, ``push`` (N) held.

    The one place the integrator is written: :func:`rk4_step` calls it on arrays, the compiled
    kernel (:mod:`segway_env.kernel`) on floats, with the same IEEE results (only ``+ − × ÷`` and
    :func:`segway_env.trig.sincos`). Stage ``j`` evaluates :func:`_accelerations` at
    ``s + c_j h k_{j−1}`` (``c = 0, ½, ½, 1``); the step is ``s + h/6 (k₁ + 2k₂ + 2k₃ + k₄)``.
    """
    hh, h6 = 0.5 * h, h / 6.0
    sin, cos = sincos(th)
    a1, b1 = _accelerations(v, sin, cos, w, force, push, M, m, b, length, inertia, g)
    v2, w2 = v + hh * a1, w + hh * b1
    sin, cos = sincos(th + hh * w)
    a2, b2 = _accelerations(v2, sin, cos, w2, force, push, M, m, b, length, inertia, g)
    v3, w3 = v + hh * a2, w + hh * b2
    sin, cos = sincos(th + hh * w2)
    a3, b3 = _accelerations(v3, sin, cos, w3, force, push, M, m, b, length, inertia, g)
    v4, w4 = v + h * a3, w + h * b3
    sin, cos = sincos(th + h * w3)
    a4, b4 = _accelerations(v4, sin, cos, w4, force, push, M, m, b, length, inertia, g)
    return (
        x + h6 * (v + 2.0 * v2 + 2.0 * v3 + v4),
        v + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
        th + h6 * (w + 2.0 * w2 + 2.0 * w3 + w4),
        w + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
    )


def rk4_step(x: ArrayLike, u: ArrayLike, dt: float, params: ParamsLike = None, substeps: int = 1) -> FloatArray:
    """Advance the state by ``dt`` seconds with classical RK4 (:func:`rk4_stages`), ``u`` held (zero-order hold).

    ``substeps`` RK4 steps of ``dt / substeps`` are taken; the local error is O(h⁵), the global
    error O(h⁴) (``tests/segway_env/test_dynamics.py`` checks the order). ``x``, ``u`` and
    ``params`` as :func:`segway_rhs`.
    """
    if substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
    s = np.asarray(x, dtype=np.float64)
    if s.shape[-1:] != (4,) or s.ndim > 2:
        raise ValueError(f"x must have shape (4,) or (n, 4), got {s.shape}")
    M, m, b, length, inertia, g = _unpack(params)
    force, push = _split_input(u, s.shape[:-1])
    h = dt / substeps
    pos, vel, th, w = s[..., 0], s[..., 1], s[..., 2], s[..., 3]
    for _ in range(substeps):
        pos, vel, th, w = rk4_stages(pos, vel, th, w, force, push, h, M, m, b, length, inertia, g)
    return np.stack(np.broadcast_arrays(pos, vel, th, w), axis=-1)


def linearize(params: SegwayParams | None = None) -> tuple[FloatArray, FloatArray]:
    """Analytic Jacobians ``(A, B)`` at the upright equilibrium (corrected paper Eq. 12).

    ``A`` is 4×4, ``B`` is 4×1 for the cart force ``F`` in N.
    """
    p = params or SegwayParams()
    den = p.denominator
    ml = p.m * p.l
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [0.0, -p.pivot_inertia * p.b / den, -ml * ml * p.g / den, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, ml * p.b / den, p.total_mass * ml * p.g / den, 0.0],
        ]
    )
    B = np.array([[0.0], [p.pivot_inertia / den], [0.0], [-ml / den]])
    return A, B


def energy(x: ArrayLike, params: ParamsLike = None) -> FloatArray | float:
    """Mechanical energy ``T + U`` in J (paper Eqs. 1–2, with ``U = 0`` at the pivot height).

    Returns a float for a single state, an array ``(n,)`` for a batch.
    """
    s = np.asarray(x, dtype=np.float64)
    M, m, _b, length, inertia, g = _unpack(params)
    xdot, theta, omega = s[..., 1], s[..., 2], s[..., 3]
    kinetic = (
        0.5 * M * xdot**2
        + 0.5 * m * (xdot**2 + 2.0 * length * xdot * omega * np.cos(theta) + length**2 * omega**2)
        + 0.5 * inertia * omega**2
    )
    potential = m * g * length * np.cos(theta)
    total = kinetic + potential
    return float(total) if np.ndim(total) == 0 else np.asarray(total)
