r"""Discrete LQR state feedback with the paper's reference precompensator (§4.2, Eqs. 21–26; §6.2, Eq. 59)."""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence
from typing import Any, ClassVar

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from baselines._common import (
    DEFAULT_MAX_FORCE,
    STATE_OBS_NAMES,
    ClassicalAgent,
    FloatArray,
    State,
    check_matrix,
    check_params,
    check_weights,
    design_model,
    require_stable,
)
from segway_env import DT, CostWeights, SegwayParams

IntArray = NDArray[np.int64]

__all__ = ["LQRAgent", "LQRFeedForwardAgent", "OracleLQRAgent", "error_map"]


def error_map() -> FloatArray:
    """``E`` (4×6) with ``E @ [x, ẋ, θ, θ̇, r, ṙ] = [x − r, ẋ − ṙ, θ, θ̇]``, the tracking error."""
    E = np.zeros((4, 6))
    E[:, :4] = np.eye(4)
    E[0, 4] = -1.0
    E[1, 5] = -1.0
    return E


class LQRAgent(ClassicalAgent):
    r"""Linear-quadratic regulator on the tracking error, designed on the nominal rider (``Segway-v0``).

    The force is paper Eq. 59, :math:`F_k = -K s_k + K_r r_k`, with the state
    :math:`s = [x,\ \dot x,\ \theta,\ \dot\theta]` and the reference position ``r``; the
    action is ``a = F / max_force``, clipped to [-1, 1]. ``ṙ`` is not used (see
    :class:`LQRFeedForwardAgent` for the design that feeds it forward).

    Design
    ------
    ``K`` comes from :func:`control.dlqr` on the **exact zero-order-hold discretisation**
    :math:`(A_d, B_d) = (e^{A\,dt}, \int_0^{dt} e^{A\tau}d\tau\,B)` of the corrected upright
    linearisation (paper Eq. 12, :func:`segway_env.dynamics.linearize`) at the env's ``dt``, with
    ``Q = weights.state_matrix`` and ``R = weights.input_matrix(max_force)`` (paper Eqs. 21–25).
    Why ``dlqr`` rather than ``lqr``: the env holds the force constant over each period and its
    reward is the cost sampled once per period times ``dt``, so in the linear regime and for a
    constant reference
    :math:`\sum_k dt\,(e_k^T Q e_k + R F_k^2)` *is* the discrete LQR cost of :math:`(A_d, B_d)`,
    and ``dlqr`` is exactly optimal for the env's reward; ``lqr`` would ignore the hold (its gain
    differs by about 10 % in the position entry at ``dt = 0.01`` s, although the closed-loop poles
    barely move). Nominal closed-loop poles at ``dt = 0.01`` s, as ``ln(z)/dt``:
    −12.55, −5.26, −1.18 ± 0.77j rad/s.

    Reference precompensator (Eq. 59)
    ---------------------------------
    :math:`K_r = 1 / (C (I - A_d + B_d K)^{-1} B_d)` with ``C = [1, 0, 0, 0]``, the discrete form
    of the paper's :math:`-1 / (C (A - BK)^{-1} B)`: the unit DC gain from ``r`` to ``x``, so the
    steady-state error to a constant ``r`` is zero. The cart position is a pure integrator at the
    upright (the first column of ``A`` is zero), so :math:`K_r = K_1`, the position gain, and the
    law is feedback on :math:`[x - r, \dot x, \theta, \dot\theta]`; the equilibrium of the
    closed loop has ``x = r`` for every rider mass the loop stays stable at, whatever ``A``. The
    closed loop from ``r`` to ``x`` is low-pass: amplitude ratio (the linear ZOH model, nominal
    rider) 0.98 / 0.89 / 0.61 / 0.34 at 0.5 / 1 / 2 / 4 rad/s, never above 1.

    Measured (``tests/baselines/test_tracking.py``)
    ------------------------------------------------
    1 m step from rest, nominal rider (``gym.make("Segway-v0", rider_mass_range=None)``): 2 %
    settling time 2.87 s, steady-state error below 0.1 mm, overshoot 1.2 %, the cart first backing
    off by 0.3 m. Across rider masses 40–160 kg it never falls on steps or on the 1 m, 1 rad/s sine;
    the settling time spreads from 2.9 s (100 kg) to 5.7 s (40 kg, overshoot 6 %) and 4.2 s (160 kg).

    Parameters
    ----------
    params : SegwayParams, optional
        Nominal design model (Table 1). Never the sampled rider mass.
    max_force : float
        Force scale of the env's action, N (``a = F / max_force``).
    dt : float
        Control period, s.
    weights : CostWeights, optional
        Cost weights; ``Q``, ``R`` default to the env's reward weights.
    Q, R : array_like, optional
        Explicit 4×4 (PSD) and 1×1 (PD, force in N) weights, overriding ``weights``.

    Raises
    ------
    ValueError
        Malformed weights, or a design whose nominal closed loop is not stable.

    Examples
    --------
    >>> import gymnasium as gym
    >>> import segway_env
    >>> from baselines import LQRAgent
    >>> env = gym.make("Segway-v0", rider_mass_range=None)
    >>> agent = LQRAgent()
    >>> obs, info = env.reset(seed=0, options={"reference": "step"})
    >>> for _ in range(600):
    ...     action, _ = agent.predict(obs)
    ...     obs, reward, terminated, truncated, info = env.step(action)
    >>> bool(abs(info["state"][0] - 1.0) < 0.05 and not terminated)
    True
    """

    env_id: ClassVar[str] = "Segway-v0"
    name: ClassVar[str] = "LQR"
    obs_names: ClassVar[tuple[str, ...]] = STATE_OBS_NAMES

    def __init__(
        self,
        *,
        params: SegwayParams | None = None,
        max_force: float = DEFAULT_MAX_FORCE,
        dt: float = DT,
        weights: CostWeights | None = None,
        Q: ArrayLike | None = None,
        R: ArrayLike | None = None,
    ) -> None:
        super().__init__(max_force=max_force, dt=dt)
        self.params = check_params(params)
        self.weights = check_weights(weights)
        self.Q = check_matrix("Q", self.weights.state_matrix if Q is None else Q, (4, 4), symmetric="psd")
        self.R = check_matrix(
            "R", self.weights.input_matrix(self.max_force) if R is None else R, (1, 1), symmetric="pd"
        )
        self.A, self.B, self.Ad, self.Bd = design_model(self.params, self.dt)
        K, _, poles = control.dlqr(self.Ad, self.Bd, self.Q, self.R)
        #: State-feedback gain on the tracking error, N per unit of ``[m, m/s, rad, rad/s]``, shape (1, 4).
        self.K: FloatArray = np.asarray(K, dtype=np.float64)
        #: Nominal closed-loop poles, the eigenvalues of ``Ad − Bd K`` (z-plane).
        self.poles: FloatArray = np.asarray(poles)
        require_stable("LQRAgent", self.poles, discrete=True)
        #: Eq. 59's reference gain ``K_r``, N/m.
        self.K_r = self.reference_gain
        # Action per observation component: a = gain @ obs.
        self._gain: FloatArray = self._observation_gain() / self.max_force

    def _observation_gain(self) -> FloatArray:
        """Force per observation component ``[x, ẋ, θ, θ̇, r, ṙ]``, N per unit, shape (1, 6): Eq. 59."""
        gain = np.zeros((1, 6))
        gain[0, :4] = -self.K[0]
        gain[0, 4] = self.K_r
        return gain

    @property
    def reference_gain(self) -> float:
        """Paper Eq. 59's precompensator ``K_r = 1 / (C (I − Ad + Bd K)^{-1} Bd)`` (discrete), N/m.

        It equals ``K[0, 0]`` (the position gain) because ``x`` is a pure integrator at the upright.
        """
        C = np.array([[1.0, 0.0, 0.0, 0.0]])
        dc = C @ np.linalg.solve(np.eye(4) - (self.Ad - self.Bd @ self.K), self.Bd)
        return float(1.0 / dc[0, 0])

    def _initial_state(self, obs: FloatArray) -> State | None:
        return None

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        return obs @ self._gain[0], None

    def as_statespace(self) -> Any:
        """The static discrete controller ``a = D @ obs`` at ``dt``, inputs ``x, x_dot, theta, theta_dot, r, r_dot``."""
        return self._statespace(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((1, 0)), self._gain, self.dt)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(K={np.round(self.K, 3).tolist()}, max_force={self.max_force}, dt={self.dt})"


class LQRFeedForwardAgent(LQRAgent):
    r"""The LQR of :class:`LQRAgent` on the full tracking error, ``ṙ`` fed forward (the ``lqr-ff`` row).

    :math:`F_k = -K e_k` with :math:`e = [x - r,\ \dot x - \dot r,\ \theta,\ \dot\theta]`,
    i.e. Eq. 59 plus :math:`K_2 \dot r`. This is the LQR-optimal law for a **ramp** reference
    (constant ``ṙ``): the cart's steady velocity equals ``ṙ`` with no following error, where
    Eq. 59 lags by :math:`K_2 \dot r / K_1`. On sinusoids the ``ṙ`` channel adds a zero at
    about −0.68 rad/s to ``r → x``, which amplifies: amplitude ratio (linear ZOH model, nominal
    rider) 1.22 / 1.58 / 1.88 / 2.02 at 0.5 / 1 / 2 / 4 rad/s. The step response is that of
    :class:`LQRAgent` (``ṙ = 0``). Same design, same poles, same arguments.
    """

    name: ClassVar[str] = "LQR-ff"

    def _observation_gain(self) -> FloatArray:
        return np.asarray(-(self.K @ error_map()))


class OracleLQRAgent(ClassicalAgent):
    r"""An LQR designed for the rider's **true** mass, switched when it changes: the ceiling of gain scheduling.

    Not an agent anyone could deploy (it is told the mass, which no observation carries): it bounds
    what adapting to the rider could buy the nominal :class:`LQRAgent`. From ``schedule[i][0]``
    s on (counted in control periods from the episode start) it applies :class:`LQRAgent` designed
    with ``params`` at rider mass ``schedule[i][1]`` (the same weights, Eq. 59 law), so the
    adaptation gain of :mod:`eval.adaptation` has its ceiling ``J(lqr) / J(oracle)`` beside it.

    Parameters
    ----------
    schedule : sequence of (float, float)
        ``(time s, rider mass kg)`` pairs, times increasing from 0.
    params, max_force, dt, weights
        As :class:`LQRAgent`; ``params.m`` is replaced by each scheduled mass.
    """

    env_id: ClassVar[str] = "Segway-v0"
    name: ClassVar[str] = "LQR-oracle"
    obs_names: ClassVar[tuple[str, ...]] = STATE_OBS_NAMES

    def __init__(
        self,
        schedule: Sequence[tuple[float, float]],
        *,
        params: SegwayParams | None = None,
        max_force: float = DEFAULT_MAX_FORCE,
        dt: float = DT,
        weights: CostWeights | None = None,
    ) -> None:
        super().__init__(max_force=max_force, dt=dt)
        times = [float(t) for t, _ in schedule]
        if not times or times[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(times)):
            raise ValueError(
                f"schedule must be (time s, rider mass kg) pairs with times increasing from 0, got {list(schedule)!r}; "
                "e.g. [(0.0, 100.0), (5.0, 140.0)]"
            )
        base = check_params(params)
        #: First control period of each scheduled design.
        self.starts: IntArray = np.rint(np.asarray(times) / self.dt).astype(np.int64)
        #: The designs, one :class:`LQRAgent` per scheduled mass.
        self.designs = tuple(
            LQRAgent(params=dataclasses.replace(base, m=float(m)), max_force=max_force, dt=dt, weights=weights)
            for _, m in schedule
        )
        self._gains: FloatArray = np.vstack([d._gain for d in self.designs])  # (len(schedule), 6)

    def _initial_state(self, obs: FloatArray) -> State | None:
        return (np.zeros(obs.shape[0]),)

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        if state is None:  # pragma: no cover - predict always passes a state for stateful agents
            raise RuntimeError("OracleLQRAgent._control needs a state")
        period = state[0]
        which = np.searchsorted(self.starts, period, side="right") - 1
        return np.einsum("ni,ni->n", obs, self._gains[which]), (period + 1.0,)

    def as_statespace(self) -> Any:
        """The first scheduled design's static controller (the design of the episode start)."""
        return self.designs[0].as_statespace()
