"""The linear closed loop of an agent's :meth:`as_statespace` around the upright linearisation (paper §6.1).

A small helper for the agents' own checks and for ``segway-paper``; the benchmark's frequency
analysis of every agent (margins, ‖T‖∞ across the mass grid) is :mod:`eval.frequency`.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np

from baselines._common import check_params
from segway_env import SegwayParams
from segway_env.dynamics import OUTPUT_MATRIX, linearize

__all__ = ["CLOSED_LOOP_OUTPUTS", "PLANT_OUTPUTS", "closed_loop", "linear_plant"]

#: Outputs of :func:`closed_loop`: the plant state and the normalised action.
CLOSED_LOOP_OUTPUTS = ("x", "x_dot", "theta", "theta_dot", "a")


#: Outputs of :func:`linear_plant`: the state, then the measurements of paper Eq. 13.
PLANT_OUTPUTS = ("x", "x_dot", "theta", "theta_dot", "y_x", "y_theta")


def linear_plant(params: SegwayParams, max_force: float, dt: float | None = None) -> control.StateSpace:
    """The upright linearisation driven by the normalised action ``a`` (``F = max_force · a``).

    Input ``a``; outputs :data:`PLANT_OUTPUTS`; discretised by zero-order hold at ``dt`` s when
    given (a discrete controller sees the plant the env's ZOH makes). The one plant model of
    :func:`closed_loop` and of :mod:`eval.frequency`.
    """
    A, B = linearize(params)
    C = np.vstack([np.eye(4), OUTPUT_MATRIX])
    plant = control.ss(A, B * max_force, C, np.zeros((6, 1)))
    if dt:
        plant = control.c2d(plant, dt, method="zoh")
    return control.ss(
        plant.A, plant.B, plant.C, plant.D, plant.dt, inputs=["a"], outputs=list(PLANT_OUTPUTS), name="plant"
    )


def closed_loop(agent: Any, params: SegwayParams | None = None) -> Any:
    """Close ``agent.as_statespace()`` around the linearised plant with parameters ``params``.

    The plant is :func:`segway_env.dynamics.linearize` of ``params`` (the *true* plant, e.g. a
    rider mass other than the agent's design), driven by ``F = max_force · a`` and discretised
    by zero-order hold at the controller's ``dt`` when the controller is discrete. Its outputs
    are the state ``x, x_dot, theta, theta_dot`` and the measurements ``y_x, y_theta``
    (paper Eq. 13), which the controller's inputs are connected to by name.

    Parameters
    ----------
    agent : classical agent
        Anything with ``as_statespace()`` and ``max_force`` (N).
    params : SegwayParams, optional
        The plant; Table 1 if omitted.

    Returns
    -------
    control.StateSpace
        From ``[r, r_dot]`` to :data:`CLOSED_LOOP_OUTPUTS`; continuous or discrete like the controller.
    """
    p = check_params(params)
    if not callable(getattr(agent, "as_statespace", None)):
        raise TypeError(f"agent must have an as_statespace() method, got {type(agent).__name__}")
    ctrl = agent.as_statespace()
    plant = linear_plant(p, float(agent.max_force), ctrl.dt if ctrl.dt else None)
    return control.interconnect(
        [plant, ctrl],
        inplist=["r", "r_dot"],
        outlist=list(CLOSED_LOOP_OUTPUTS),
        inputs=["r", "r_dot"],
        outputs=list(CLOSED_LOOP_OUTPUTS),
        name=f"{agent.name} closed loop",
        check_unused=False,  # the state-feedback agents leave y_x, y_theta open, the observer x_dot, theta_dot
    )
