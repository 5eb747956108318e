r"""LQR on a steady-state Kalman estimate from the measured outputs (paper §4.3–4.4, Eqs. 28–33)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import control
import numpy as np

from baselines._common import (
    DEFAULT_MAX_FORCE,
    MEASURED_OBS_NAMES,
    ClassicalAgent,
    FloatArray,
    State,
    check_positive,
    require_stable,
)
from baselines.lqr import LQRAgent
from segway_env import DT, CostWeights, SegwayParams
from segway_env.dynamics import OUTPUT_MATRIX, linearize, segway_rhs
from segway_env.env import DEFAULT_MEASURED_NOISE

__all__ = ["ObserverLQRAgent", "disturbance_inputs"]


def disturbance_inputs(params: SegwayParams, dt: float) -> FloatArray:
    """ZOH input matrix ``[G_F, G_P]`` (4×2) of a force at the cart and a push at the rider's centre of mass.

    The push column is read off :func:`segway_env.dynamics.segway_rhs` (the accelerations are
    linear in the push), so the observer's noise model uses the env's own physics.
    """
    A, B = linearize(params)
    zero = np.zeros(4)
    push = np.asarray(segway_rhs(0.0, zero, np.array([0.0, 1.0]), params)) - np.asarray(
        segway_rhs(0.0, zero, np.array([0.0, 0.0]), params)
    )
    G = np.hstack([B, push.reshape(4, 1)])
    return np.asarray(control.c2d(control.ss(A, G, np.eye(4), np.zeros((4, 2))), dt, method="zoh").B)


class ObserverLQRAgent(ClassicalAgent):
    r"""The LQR gain of :class:`LQRAgent` applied to a Kalman estimate of the state (``SegwayMeasured-v0``).

    The agent sees only ``y = [x, θ] + v`` (paper Eq. 13, ``C = OUTPUT_MATRIX``) and the
    reference; it reconstructs ``ẋ`` and ``θ̇`` with a steady-state discrete Kalman filter on the
    exact ZOH model :math:`(A_d, B_d)` at ``dt``, in the *current-estimate* form (the measurement
    taken at step ``k`` corrects the estimate used at step ``k``, no extra period of lag):

    .. math::

        \hat s_{k|k} = \hat s_{k|k-1} + M (y_k - C \hat s_{k|k-1}), \qquad
        F_k = -K \hat s_{k|k} + K_r r_k, \qquad
        \hat s_{k+1|k} = A_d \hat s_{k|k} + B_d F_k .

    This is paper Eq. 32 sampled, with the control law of Eq. 33. ``M = P Cᵀ (C P Cᵀ + R_v)⁻¹``
    comes from the a-priori covariance ``P`` returned by :func:`control.dlqe` (whose own gain
    ``L = A_d M`` is the one-step predictor form). Noise model:

    - measurement noise ``R_v = diag(noise_std²)``, by default the std of ``SegwayMeasured-v0``
      (:data:`segway_env.env.DEFAULT_MEASURED_NOISE`, 5 mm and 2 mrad);
    - process noise on the two directions disturbances enter (:func:`disturbance_inputs`): a
      force at the cart, std ``process_noise_std`` N (default 100 N; unmodelled forces, a slope's
      gravity component, the rider-mass mismatch), and a push at the rider's centre of mass, std
      ``push_noise_std`` N (default 200 N; pushes, terrain bumps felt through the rider).
      Modelling only the cart force (as before) left an error mode at −1.59 ± 0.84j rad/s,
      hardly faster than the regulator's dominant pair and slower than its other poles: a push
      enters in a direction the filter did not expect, and the estimate lagged it. With both channels the nominal error poles, as ``ln(z)/dt``, are
      −40.6 ± 40.5j and −12.8 ± 12.8j rad/s, all faster than every regulator pole (−12.55,
      −5.26, −1.18 ± 0.77j) and 10× the dominant pair.

    The filter is fed the force the agent *commanded*, clipped to ``±max_force`` (and to
    ``±force_limit`` if the agent is told the actuator limit): the agent cannot see the applied
    force. An env with ``actuation_delay`` breaks that assumption — the filter then believes in
    a force that has not acted yet — and the estimate is biased during every transient.

    By the separation principle the nominal closed loop has the poles of ``A_d − B_d K`` (the
    LQR) and of ``A_d − L C`` (the filter); both are checked at construction.

    Memory (``state``)
    ------------------
    ``(s_pred,)``: the a-priori estimate :math:`\hat s_{k|k-1}`, shape ``(n, 4)``. A fresh episode
    starts from the first measurement with zero velocities, :math:`[y_x, 0, y_\theta, 0]`. The
    a-posteriori estimate of the last call is kept in :attr:`last_estimate` for plots.

    Measured (``tests/baselines/test_tracking.py``)
    ------------------------------------------------
    1 m step on ``SegwayMeasured-v0`` with its default noise, nominal rider: 2 % settling time
    2.89 s (the full-state LQR: 2.87 s), steady-state error about 6 mm (the sensor noise makes the
    cart wander slowly by a few mm); across 40–160 kg the settling time spreads over 2.9–6.1 s and
    it never falls. From an estimate 0.3 m, 0.5 m/s, 0.05 rad and 0.4 rad/s wrong the position and
    tilt errors are at the noise level (RMS below 7.5 mm, 3 mrad) after 1 s. On the benchmark
    (8 seeds): ``push`` scores 1.10 against MRAC (the cart-force-only model: 0.26); on
    ``rough-terrain`` 3 of 8 riders still fall where the LQR drops none (a cart-force std of 300 N
    brings that to 1 of 8 at 12–40 % more cost on ``step``, ``noise`` and ``push``).

    Parameters
    ----------
    params, max_force, dt, weights
        As :class:`LQRAgent` (the same gain is used).
    noise_std : (float, float)
        Measurement noise std of position (m) and tilt (rad) assumed by the filter.
    process_noise_std : float
        Std of the force disturbance at the cart assumed by the filter, N per sample.
    push_noise_std : float
        Std of the push at the rider's centre of mass assumed by the filter, N per sample.
    force_limit : float, optional
        Actuator saturation the agent knows about, N; the filter's input is clipped to it.
    """

    env_id: ClassVar[str] = "SegwayMeasured-v0"
    name: ClassVar[str] = "Kalman-LQR"
    obs_names: ClassVar[tuple[str, ...]] = MEASURED_OBS_NAMES

    def __init__(
        self,
        *,
        params: SegwayParams | None = None,
        max_force: float = DEFAULT_MAX_FORCE,
        dt: float = DT,
        weights: CostWeights | None = None,
        noise_std: Sequence[float] = DEFAULT_MEASURED_NOISE,
        process_noise_std: float = 100.0,
        push_noise_std: float = 200.0,
        force_limit: float | None = None,
    ) -> None:
        super().__init__(max_force=max_force, dt=dt)
        self.lqr = LQRAgent(params=params, max_force=max_force, dt=dt, weights=weights)
        self.params = self.lqr.params
        self.K = self.lqr.K
        self.Ad, self.Bd = self.lqr.Ad, self.lqr.Bd
        std = np.asarray(noise_std, dtype=np.float64)
        if std.shape != (2,) or not np.all(np.isfinite(std)) or np.any(std <= 0.0):
            raise ValueError(
                "noise_std must be two finite stds > 0 (position in m, tilt in rad), got "
                f"{noise_std!r}; e.g. noise_std=(0.005, 0.002)"
            )
        self.noise_std = (float(std[0]), float(std[1]))
        self.process_noise_std = check_positive("process_noise_std", process_noise_std, "N")
        self.force_limit = (
            None if force_limit is None else min(check_positive("force_limit", force_limit, "N"), self.max_force)
        )
        self.C = np.array(OUTPUT_MATRIX)
        Rv = np.diag(std**2)
        self.push_noise_std = check_positive("push_noise_std", push_noise_std, "N")
        #: Noise input matrix (ZOH), columns: force at the cart, push at the rider's centre of mass, shape (4, 2).
        self.G: FloatArray = disturbance_inputs(self.params, self.dt)
        Qn = np.diag([self.process_noise_std**2, self.push_noise_std**2])
        L, P, est_poles = control.dlqe(self.Ad, self.G, self.C, Qn, Rv)
        #: A-priori steady-state error covariance of the filter, shape (4, 4).
        self.P: FloatArray = np.asarray(P)
        #: Predictor gain of :func:`control.dlqe`, ``L = Ad M``, shape (4, 2).
        self.L: FloatArray = np.asarray(L)
        #: Current-estimate (filter) gain, shape (4, 2).
        self.M: FloatArray = self.P @ self.C.T @ np.linalg.inv(self.C @ self.P @ self.C.T + Rv)
        #: Poles of the estimation error, eigenvalues of ``Ad − L C``.
        self.estimator_poles: FloatArray = np.asarray(est_poles)
        require_stable("ObserverLQRAgent (Kalman filter)", self.estimator_poles, discrete=True)
        self.poles: FloatArray = np.concatenate([self.lqr.poles, self.estimator_poles])
        # Eq. 59 as in LQRAgent: the reference enters as K_r r (= K_1 r), r_dot is not used.
        self._ref_map = np.zeros((4, 2))
        self._ref_map[0, 0] = self.lqr.K_r / self.K[0, 0]
        self.last_estimate: FloatArray = np.zeros((0, 4))

    def _initial_state(self, obs: FloatArray) -> State | None:
        s = np.zeros((obs.shape[0], 4))
        s[:, 0] = obs[:, 0]
        s[:, 2] = obs[:, 1]
        return (s,)

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        if state is None:  # pragma: no cover - predict always passes a state for stateful agents
            raise RuntimeError("ObserverLQRAgent._control needs a state")
        s_pred = state[0]
        innovation = obs[:, :2] - s_pred @ self.C.T
        s_post = s_pred + innovation @ self.M.T
        error = s_post - obs[:, 2:] @ self._ref_map.T
        force = -(error @ self.K.T)[:, 0]
        limit = self.max_force if self.force_limit is None else self.force_limit
        applied = np.clip(force, -limit, limit)
        s_next = s_post @ self.Ad.T + applied[:, None] @ self.Bd.T
        self.last_estimate = s_post
        return force / self.max_force, (s_next,)

    def as_statespace(self) -> Any:
        r"""The linear (unsaturated) observer-controller at ``dt``, state :math:`\hat s_{k|k-1}`.

        Inputs ``y_x, y_theta, r, r_dot``; output ``a``. With ``Φ = I − M C`` and
        ``A_K = A_d − B_d K``: ``A = A_K Φ``, ``B = [A_K M, B_d K E]``, ``C = −K Φ / F_max``,
        ``D = [−K M, K E] / F_max``, where ``E`` maps ``[r, ṙ]`` into the state.
        """
        I4 = np.eye(4)
        phi = I4 - self.M @ self.C
        AK = self.Ad - self.Bd @ self.K
        KE = self.K @ self._ref_map
        A = AK @ phi
        B = np.hstack([AK @ self.M, self.Bd @ KE])
        C = -(self.K @ phi) / self.max_force
        D = np.hstack([-(self.K @ self.M), KE]) / self.max_force
        return self._statespace(A, B, C, D, self.dt)
