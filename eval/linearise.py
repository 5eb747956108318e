r"""The linear controller of an agent, as the sampled-data system it runs as (observation → action).

Every agent acts once per control period ``dt`` and the env holds the force over the period, so
every controller is analysed in discrete time with the plant discretised by zero-order hold at
``dt`` (:mod:`eval.frequency`):

- an agent with ``as_statespace()`` gives its controller; a discrete one is used as is, a
  continuous one (MRAC's frozen law) is discretised by zero-order hold at ``dt`` (a static gain is
  the same gain, sampled);
- a stateless agent without it (a learned policy) is linearised at **its own equilibrium** by
  central finite differences of ``predict(deterministic=True)``. A policy whose action at
  observation 0 is not zero (a bias: 68.4 N for the zoo's PPO, 106.3 N for its SAC, measured
  2026-12-16; they command zero force at x* = −0.24 m and −0.15 m) does not rest at the upright
  with the cart at 0: the only equilibria of the plant have ``ẋ = θ = θ̇ = 0`` and zero force,
  so we look for the cart offset ``x*`` at which the policy's action vanishes (observation of
  the state ``[x*, 0, 0, 0]`` with ``r = ṙ = 0``, by bisection over ±:data:`SEARCH_RANGE` m)
  and take the derivatives there. The bias ``a(0)``
  (in N) and ``x*`` are reported; when no such ``x*`` exists the derivatives are taken at 0 and
  the report says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

import segway_env
from baselines import MEASURED_OBS_NAMES, STATE_OBS_NAMES
from eval.registry import ENV_IDS, agent_env_id, agent_name
from segway_env.dynamics import OUTPUT_MATRIX

__all__ = ["FD_STEP", "SEARCH_RANGE", "Linearisation", "controller_of", "equilibrium_observation", "linearise_policy"]

FloatArray = NDArray[np.float64]
#: Step of the finite-difference linearisation of a policy, in observation units.
FD_STEP = 1e-3
#: Half-width of the cart-offset search for a policy's equilibrium, m.
SEARCH_RANGE = 5.0
#: Action normalisation of the registered envs, N per unit action.
MAX_FORCE = 500.0
#: The controllers' input names per observation type: the plant's outputs (:func:`baselines.linear_plant`).
OBS_NAMES = {"state": list(STATE_OBS_NAMES), "measured": list(MEASURED_OBS_NAMES)}


@dataclass(frozen=True)
class Linearisation:
    """How an agent's controller was obtained.

    Attributes
    ----------
    source : str
        ``"as_statespace"``, ``"as_statespace, ZOH at dt"``, ``"finite differences"`` or why there is none.
    bias_force : float or None
        Force the policy commands at observation 0, N (finite differences only).
    equilibrium_offset : float or None
        Cart offset ``x*`` at which it commands zero force, m; ``None`` if none was found.
    """

    source: str
    bias_force: float | None = None
    equilibrium_offset: float | None = None


def _is_discrete(sys: control.StateSpace) -> bool:
    return sys.dt is not None and sys.dt is not True and float(sys.dt) > 0


def equilibrium_observation(observe: str, x: float) -> FloatArray:
    """The observation of the rest state ``[x, 0, 0, 0]`` with ``r = ṙ = 0``."""
    s = np.array([x, 0.0, 0.0, 0.0])
    if observe == "state":
        return np.concatenate([s, [0.0, 0.0]])
    return np.concatenate([OUTPUT_MATRIX @ s, [0.0, 0.0]])


def _act(agent: Any, obs: FloatArray) -> tuple[FloatArray, Any]:
    batch = np.atleast_2d(obs).astype(np.float32)
    action, state = agent.predict(batch, state=None, episode_start=np.ones(len(batch), bool), deterministic=True)
    return np.asarray(action, dtype=np.float64).reshape(len(batch), -1)[:, 0], state


def _offset(agent: Any, observe: str) -> float | None:
    """Bisection for the cart offset where the policy's action is zero, or ``None``."""
    lo, hi = -SEARCH_RANGE, SEARCH_RANGE
    grid = np.linspace(lo, hi, 201)
    a, _ = _act(agent, np.stack([equilibrium_observation(observe, x) for x in grid]))
    sign = np.sign(a)
    zero = np.flatnonzero(sign == 0)
    if zero.size:
        return float(grid[zero[np.argmin(np.abs(grid[zero]))]])
    changes = np.flatnonzero(sign[:-1] != sign[1:])
    if changes.size == 0:
        return None
    i = int(changes[np.argmin(np.abs(grid[changes]))])  # the crossing nearest to x = 0
    lo, hi, f_lo = float(grid[i]), float(grid[i + 1]), float(a[i])
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        f_mid = float(_act(agent, equilibrium_observation(observe, mid))[0][0])
        if f_mid == 0.0:
            return mid
        if math.copysign(1.0, f_mid) == math.copysign(1.0, f_lo):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def linearise_policy(agent: Any, obs_dim: int, at: FloatArray | None = None) -> control.StateSpace | None:
    """Static controller ``a − a* = (∂a/∂obs)(obs − obs*)`` at ``at`` (default 0); ``None`` if stateful.

    Central differences of ``predict(deterministic=True)`` with step :data:`FD_STEP`, all 2·obs_dim
    perturbed observations in one batch. Discrete at the env's ``dt`` (the policy acts once a period).
    """
    h = FD_STEP
    centre = np.zeros(obs_dim) if at is None else np.asarray(at, dtype=np.float64)
    eye = np.eye(obs_dim) * h
    a, state = _act(agent, np.concatenate([centre + eye, centre - eye]))
    if state is not None:
        return None
    gain = ((a[:obs_dim] - a[obs_dim:]) / (2 * h)).reshape(1, obs_dim)
    return control.ss(np.zeros((0, 0)), np.zeros((0, obs_dim)), np.zeros((1, 0)), gain, segway_env.DT)


def controller_of(agent: Any) -> tuple[control.StateSpace | None, Linearisation]:
    """The agent's sampled-data controller (observation → normalised action, discrete at ``dt``) and its origin."""
    observe = ENV_IDS[agent_env_id(agent)]
    obs_dim = len(OBS_NAMES[observe])
    if callable(getattr(agent, "as_statespace", None)):
        sys = agent.as_statespace()
        if not isinstance(sys, control.StateSpace):
            sys = control.ss(sys)
        if sys.ninputs != obs_dim or sys.noutputs != 1:
            raise ValueError(
                f"agent {agent_name(agent)!r}.as_statespace() maps {sys.ninputs} inputs to {sys.noutputs} outputs; "
                f"expected the {obs_dim} observations {OBS_NAMES[observe]} to 1 normalised action"
            )
        if _is_discrete(sys):
            return sys, Linearisation("as_statespace")
        dt = float(getattr(agent, "dt", segway_env.DT))
        if sys.nstates:
            disc = control.c2d(sys, dt, method="zoh")
        else:
            disc = control.ss(np.zeros((0, 0)), np.zeros((0, obs_dim)), np.zeros((1, 0)), sys.D, dt)
        return disc, Linearisation("as_statespace, ZOH at dt")
    a0, state = _act(agent, np.zeros(obs_dim))
    if state is not None:
        return None, Linearisation("n/a: stateful policy without as_statespace()")
    bias = float(a0[0]) * MAX_FORCE
    x_star = _offset(agent, observe)
    at = equilibrium_observation(observe, 0.0 if x_star is None else x_star)
    sys = linearise_policy(agent, obs_dim, at)
    source = "finite differences" if x_star is not None else "finite differences at 0 (no equilibrium found)"
    return sys, Linearisation(source, bias, x_star)
