r"""``sin`` and ``cos`` in plain arithmetic: the same bits from numpy arrays and from compiled floats.

:func:`sincos` is fdlibm's algorithm (the ``sin``/``cos`` of FreeBSD and musl): the argument is
reduced to ``y = x − n π/2`` with ``|y| <= π/4`` (Cody–Waite, ``π/2`` split into three parts of
33 bits, so the reduction is exact for ``|x| < 2^{20} π/2`` rad), ``sin y`` and ``cos y`` are
fdlibm's minimax polynomials of degree 13 and 14 with the reduction's low part carried, and the
quadrant ``n mod 4`` swaps and signs them. Results are within one unit in the last place of the
correctly rounded values. The code is only ``+ − × ÷`` and ``floor`` (no branch, no libm call),
so

- numpy evaluates it element-wise on arrays (:func:`segway_env.dynamics.segway_rhs`) and numba
  compiles it for floats (:mod:`segway_env.kernel`) with identical IEEE results, and
- the compiler can vectorise a loop that calls it (libm's ``sin`` is a call per element).

References
----------
Sun Microsystems, fdlibm 5.3: ``k_sin.c``, ``k_cos.c``, ``e_rem_pio2.c``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["sincos"]

_INV_PIO2 = 6.36619772367581382433e-01  # 2/π
_TO_INT = 6755399441055744.0  # 1.5 · 2^52: x + _TO_INT - _TO_INT rounds x to an integer (|x| < 2^51)
_PIO2_1 = 1.57079632673412561417e00  # first 33 bits of π/2
_PIO2_2 = 6.07710050630396597660e-11  # second 33 bits of π/2
_PIO2_2T = 2.02226624879595063154e-21  # π/2 − _PIO2_1 − _PIO2_2
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


def sincos(x: Any) -> tuple[Any, Any]:
    """``(sin x, cos x)`` of ``x`` in rad, a float or an array (module docstring)."""
    n = (x * _INV_PIO2 + _TO_INT) - _TO_INT  # nearest integer to x / (π/2)
    t = x - n * _PIO2_1
    w = n * _PIO2_2
    r = t - w
    w = n * _PIO2_2T - ((t - r) - w)
    hi = r - w  # y = hi + lo, |y| <= π/4
    lo = (r - hi) - w
    z = hi * hi
    v = z * hi
    sin_y = hi - ((z * (0.5 * lo - v * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6))))) - lo) - v * _S1)
    half_z = 0.5 * z
    one_minus = 1.0 - half_z
    poly = z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    cos_y = one_minus + (((1.0 - one_minus) - half_z) + (z * poly - hi * lo))
    # quadrant n mod 4 from its two low bits, as 0.0 / 1.0 (products with them are exact)
    half = np.floor(n * 0.5)
    odd = n - 2.0 * half
    second = half - 2.0 * np.floor(n * 0.25)
    even = 1.0 - odd
    sin_x = (sin_y * even + cos_y * odd) * (1.0 - 2.0 * second)
    cos_x = (cos_y * even + sin_y * odd) * (1.0 - 2.0 * (odd + second - 2.0 * odd * second))
    return sin_x, cos_x
