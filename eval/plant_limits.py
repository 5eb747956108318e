r"""What the plant allows: the largest tilt full force can stop, and the step that saturates the LQR.

The largest tilt full force can stop
------------------------------------
From the equations of motion (:mod:`segway_env.dynamics`), with the rider at rest (``θ̇ = 0``)
and the cart at rest (no friction force), the tilt accelerates as

.. math::

    \ddot\theta = \frac{(M + m)\, m g l \sin\theta - m l \cos\theta\, F}{(M + m)(I + m l^2) - m^2 l^2 \cos^2\theta},

so a forward force ``F`` decelerates a forward tilt only while ``F > (M + m) g tan θ``. With the
actuator's full force ``F_max`` the rider can be stopped from rest only below

.. math::

    \theta_{lim}(m) = \arctan\frac{F_{max}}{(M + m)\, g},

0.434 rad at the nominal 100 kg with 500 N (0.374 at 120 kg, 0.328 at 140 kg, 0.292 at 160 kg);
beyond it ``θ̈ > 0`` whatever the controller does, and the rider falls. Below it a controller
must still spend the force well: the nominal LQR, which saturates and overshoots, falls from
tilts well inside ``θ_lim`` (the ``tilt-edge`` scenario, :mod:`eval.scenarios`).

The step that saturates the LQR
-------------------------------
At the first period of a step of ``A`` metres the LQR (:class:`baselines.LQRAgent`) asks for
``|K_1| A`` newtons, ``K_1`` its position gain: near and beyond :func:`lqr_saturating_step` the
linear law is clipped from the start and the tilt it builds grows with ``A``, while ``θ_lim``
shrinks with the rider's mass, so long steps fail first for heavy riders (``heavy-step``).
"""

from __future__ import annotations

import math

from segway_env import SegwayParams
from segway_env.config import EnvConfig

__all__ = ["DEFAULT_MAX_FORCE", "lqr_saturating_step", "tilt_limit"]

#: The env's full force, N (the default ``max_force`` of :class:`segway_env.config.EnvConfig`).
DEFAULT_MAX_FORCE = EnvConfig().max_force


def tilt_limit(rider_mass: float, max_force: float = DEFAULT_MAX_FORCE, params: SegwayParams | None = None) -> float:
    """``θ_lim = atan(F_max / ((M + m) g))``, rad: the largest tilt from rest that full force can stop.

    >>> round(tilt_limit(100.0), 3), round(tilt_limit(140.0), 3)
    (0.434, 0.328)
    """
    if not (math.isfinite(rider_mass) and rider_mass > 0):
        raise ValueError(f"rider_mass must be a finite mass > 0 kg, got {rider_mass!r}")
    if not (math.isfinite(max_force) and max_force > 0):
        raise ValueError(f"max_force must be a finite force > 0 N, got {max_force!r}")
    return (params or SegwayParams()).with_rider_mass(rider_mass).tilt_limit(max_force)


def lqr_saturating_step(max_force: float = DEFAULT_MAX_FORCE) -> float:
    """``F_max / |K_1|``, m: the step beyond which the nominal LQR's first force exceeds ``max_force``."""
    from baselines import LQRAgent

    return max_force / abs(float(LQRAgent().K[0, 0]))
