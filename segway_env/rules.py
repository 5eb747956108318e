"""The rules of a control period besides physics and cost: the applied force and the fall test.

Each is written once, as a plain function of floats or arrays: numpy evaluates it on arrays, the
compiled kernel (:mod:`segway_env.kernel`) on floats, with the same results; every env and
backend calls these. The constants are fields of :class:`segway_env.config.EnvConfig`
(``max_force``, ``force_limit``, ``actuation_delay``, ``fall_angle``, ``track_limit``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["applied_force", "delayed", "fallen"]


def applied_force(action: Any, max_force: Any, force_limit: Any) -> Any:
    """Cart force in N of a normalised action: ``clip(a, −1, 1) · max_force``, then saturated at ``±force_limit``.

    ``force_limit`` is ``inf`` when there is no actuator saturation.
    """
    force = np.minimum(np.maximum(action, -1.0), 1.0) * max_force
    return np.minimum(np.maximum(force, -force_limit), force_limit)


def delayed(line: Any, position: int, force: float) -> float:
    """The force of ``len(line)`` periods ago, from the delay line ``line`` (a ring buffer); ``force`` enters it.

    ``position`` is the slot of the oldest entry (the caller advances it by one, modulo the length).
    """
    applied = line[position]
    line[position] = force
    return applied  # type: ignore[no-any-return]


def fallen(x: Any, x_dot: Any, theta: Any, theta_dot: Any, fall_angle: Any, track_limit: Any) -> Any:
    """Whether the episode ends: ``|θ| > fall_angle``, ``|x| > track_limit`` or a non-finite state.

    ``v - v == 0`` is false exactly for NaN and ±inf, so the test needs no ``isfinite``.
    """
    inside = (np.abs(theta) <= fall_angle) & (np.abs(x) <= track_limit)
    finite = (x_dot - x_dot == 0.0) & (theta_dot - theta_dot == 0.0)
    return np.logical_not(inside & finite)
