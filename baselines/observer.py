r"""LQR (or the MPC around it) on a steady-state Kalman estimate from the measured outputs (paper §4.3–4.4, Eqs. 28–33)."""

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
    check_nonnegative,
    check_positive,
    require_stable,
)
from baselines.lqr import LQRAgent
from baselines.mpc import MPCAgent
from segway_env import DT, CostWeights, SegwayParams
from segway_env.dynamics import OUTPUT_MATRIX, linearize, segway_rhs
from segway_env.env import DEFAULT_MEASURED_NOISE

__all__ = ["ObserverLQRAgent", "disturbance_inputs"]

#: The laws :class:`ObserverLQRAgent` can apply to its estimate.
_REGULATORS = ("lqr", "mpc")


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
    exact ZOH model :math:`(A_d, B_d)` at ``dt``, augmented by one disturbance state ``d`` (N): a
    force at the cart that the filter models as a random walk (an integrating disturbance). In
    the *current-estimate* form (the measurement taken at step ``k`` corrects the estimate used
    at step ``k``, no extra period of lag), with :math:`z = [s;\ d]`:

    .. math::

        \hat z_{k|k} = \hat z_{k|k-1} + M (y_k - C_f \hat z_{k|k-1}), \qquad
        F_k = -K \hat s_{k|k} + K_r r_k\ [-\ \hat d_{k|k}], \qquad
        \hat z_{k+1|k} = A_f \hat z_{k|k} + B_f F_k ,

    with :math:`A_f = [[A_d, B_d], [0, 1]]`, :math:`B_f = [B_d; 0]`, :math:`C_f = [C, 0]`. This is
    paper Eq. 32 sampled, with the control law of Eq. 33. ``M = P C_fᵀ (C_f P C_fᵀ + R_v)⁻¹``
    comes from the a-priori covariance ``P`` returned by :func:`control.dlqe` (whose own gain
    ``L = A_f M`` is the one-step predictor form). Noise model, one channel per place a
    disturbance enters:

    - measurement noise ``R_v = diag(noise_std²)``, by default the std of ``SegwayMeasured-v0``
      (:data:`segway_env.env.DEFAULT_MEASURED_NOISE`, 5 mm and 2 mrad);
    - white process noise on the two directions of :func:`disturbance_inputs`: a force at the
      cart, std ``process_noise_std`` (default 25 N per sample), and a push at the rider's centre
      of mass, std ``push_noise_std`` (default 200 N; the column is read off the env's physics);
    - the slope / terrain force ``d``: a grade under the wheel tilts the ground's reaction, so it
      pushes horizontally at the contact, i.e. along the force's own column ``B_d``; it lasts as
      long as the wheel climbs, so it is a state, ``d_{k+1} = d_k + w``, with ``w`` of std
      ``slope_noise_std`` (default 100 N per sample). ``slope_noise_std=0`` drops the state.

    Why the terrain force is a state: on ``rough-terrain`` the model residual of the true states
    has a cart-force part that is *coloured* (it lasts the fraction of a second of a bump and
    follows the grade force ``−(M + m) g h'(x)``), which white noise cannot represent: without
    ``d`` the velocity estimates err for as long as the wheel climbs, and a constant force at the
    cart leaves them off for good; with ``d`` the estimate is exact and ``d̂`` converges to the
    force (tested).

    ``compensate=True`` also subtracts ``d̂`` from the force (disturbance-observer control, offset
    free). It is off by default: the filter believes the commanded force acts at once and in
    full, so under an ``actuation_delay`` or a ``force_limit`` the agent is not told of, ``d̂``
    learns the actuator's error and the compensation feeds it back.

    The filter is fed the force the agent *commanded*, clipped to ``±max_force`` (and to
    ``±force_limit`` if the agent is told the actuator limit): the agent cannot see the applied
    force. An env with ``actuation_delay`` breaks that assumption — the filter then believes in
    a force that has not acted yet — and the estimate is biased during every transient.

    By the separation principle the nominal closed loop has the poles of ``A_d − B_d K`` (the
    LQR) and of ``A_f − L C_f`` (the filter), with or without compensation; both are checked at
    construction.

    The law on the estimate
    -----------------------
    ``regulator="lqr"`` (the default, paper Eq. 33) applies ``K`` to the estimate. ``regulator="mpc"``
    applies :class:`baselines.MPCAgent` to it instead (built with the same model, weights and
    ``force_limit``): its reference governor moves the target towards ``r`` only as far as the
    LQR plan from ``ŝ`` stays within the force and tilt bounds, and its QP plans the force where
    the plan from ``ŝ`` would break the force limit or the tilt limit; elsewhere it is ``K`` on
    the estimate, as with ``"lqr"``. This is the law an engineer ships on a saturating actuator:
    the linear one drops the rider wherever a long step or a large tilt saturates it. The filter
    is unchanged (it is fed the commanded force, which the MPC keeps within the limit); the MPC's
    counters (``fallbacks``, ``qp_rows``, …) are on :attr:`mpc`.

    Memory (``state``)
    ------------------
    ``(z_pred,)``: the a-priori estimate :math:`\hat z_{k|k-1} = [x, ẋ, θ, θ̇, d]`, shape
    ``(n, 5)`` (``(n, 4)`` with ``slope_noise_std=0``); with ``regulator="mpc"`` followed by the
    MPC's memory (:meth:`baselines.MPCAgent.initial_memory`, the target held at the first
    measured position). A fresh episode starts from the first
    measurement with zero velocities and ``d = 0``. The a-posteriori estimates of the last call
    are kept in :attr:`last_estimate` (the state, ``(n, 4)``) and :attr:`last_disturbance`
    (``d̂``, N) for plots.

    Checked
    -------
    ``tests/baselines/test_observer_targets.py`` holds its targets on the board's own episodes
    (``push`` against MRAC, ``rough-terrain`` falls against the LQR's) and
    ``tests/baselines/test_tracking.py`` its 1 m step across rider masses; its scores are on the
    board (``leaderboard/LEADERBOARD.md``).

    Parameters
    ----------
    params, max_force, dt, weights
        As :class:`LQRAgent` (the same gain is used).
    noise_std : (float, float)
        Measurement noise std of position (m) and tilt (rad) assumed by the filter.
    process_noise_std : float
        Std of the white force disturbance at the cart assumed by the filter, N per sample.
    push_noise_std : float
        Std of the push at the rider's centre of mass assumed by the filter, N per sample.
    slope_noise_std : float
        Std of the per-sample change of the slope / terrain force ``d`` at the cart, N; 0 drops
        the state (the four-state filter).
    compensate : bool
        Subtract the estimate ``d̂`` from the force (needs ``slope_noise_std > 0``).
    force_limit : float, optional
        Actuator saturation the agent knows about, N; the filter's input is clipped to it.
    feed_forward : bool
        Feed ``ṙ`` forward as :class:`LQRFeedForwardAgent` does: the gain acts on the estimated
        tracking error ``[x̂ − r, ẋ̂ − ṙ, θ̂, θ̇̂]`` (the ``kalman-lqr-ff`` row).
    regulator : {"lqr", "mpc"}
        The law on the estimate: ``"lqr"`` (default) the gain ``K``, paper Eq. 33; ``"mpc"`` the
        constrained :class:`MPCAgent` around the same gain (its reference governor, force limit
        and tilt limit; the same ``force_limit``), fed ``ŝ`` and, with ``feed_forward``, ``ṙ``.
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
        process_noise_std: float = 25.0,
        push_noise_std: float = 200.0,
        slope_noise_std: float = 100.0,
        compensate: bool = False,
        force_limit: float | None = None,
        feed_forward: bool = False,
        regulator: str = "lqr",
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
        self.push_noise_std = check_positive("push_noise_std", push_noise_std, "N")
        self.slope_noise_std = check_nonnegative("slope_noise_std", slope_noise_std, "N per sample")
        if not isinstance(compensate, bool):
            raise TypeError(f"compensate must be a bool, got {compensate!r} ({type(compensate).__name__})")
        if compensate and self.slope_noise_std == 0.0:
            raise ValueError(
                "compensate=True needs a disturbance state to compensate, but slope_noise_std=0.0; "
                "pass slope_noise_std > 0 or compensate=False"
            )
        self.compensate = compensate
        if not isinstance(feed_forward, bool):
            raise TypeError(f"feed_forward must be a bool, got {feed_forward!r} ({type(feed_forward).__name__})")
        self.feed_forward = feed_forward
        self.force_limit = (
            None if force_limit is None else min(check_positive("force_limit", force_limit, "N"), self.max_force)
        )
        if regulator not in _REGULATORS:
            raise ValueError(f"regulator must be one of {list(_REGULATORS)}, got {regulator!r}; e.g. regulator='mpc'")
        self.regulator = regulator
        #: The constrained law on the estimate (``regulator="mpc"``), else ``None``; it keeps its own counters.
        self.mpc: MPCAgent | None = (
            MPCAgent(params=params, max_force=max_force, dt=dt, weights=weights, force_limit=force_limit)
            if regulator == "mpc"
            else None
        )
        self.C = np.array(OUTPUT_MATRIX)
        Rv = np.diag(std**2)
        #: Noise input matrix (ZOH), columns: force at the cart, push at the rider's centre of mass, shape (4, 2).
        self.G: FloatArray = disturbance_inputs(self.params, self.dt)
        # The filter's model: the plant plus, with slope_noise_std > 0, a random-walk force d at the cart.
        n = 5 if self.slope_noise_std > 0.0 else 4
        self.n_filter = n
        #: The filter's model ``(A_f, B_f, C_f)``: ``(Ad, Bd, C)``, augmented by ``d`` when modelled.
        self.Af: FloatArray = np.eye(n)
        self.Af[:4, :4] = self.Ad
        self.Bf: FloatArray = np.zeros((n, 1))
        self.Bf[:4] = self.Bd
        self.Cf: FloatArray = np.zeros((2, n))
        self.Cf[:, :4] = self.C
        Gf = np.zeros((n, n - 2))
        Gf[:4, :2] = self.G
        noise = [self.process_noise_std**2, self.push_noise_std**2]
        if n == 5:
            self.Af[:4, 4:] = self.Bd  # d enters where the force does
            Gf[4, 2] = 1.0
            noise.append(self.slope_noise_std**2)
        L, P, est_poles = control.dlqe(self.Af, Gf, self.Cf, np.diag(noise), Rv)
        #: A-priori steady-state error covariance of the filter, shape (n, n) (n = 5 with ``d``).
        self.P: FloatArray = np.asarray(P)
        #: Predictor gain of :func:`control.dlqe`, ``L = A_f M``, shape (n, 2).
        self.L: FloatArray = np.asarray(L)
        #: Current-estimate (filter) gain, shape (n, 2).
        self.M: FloatArray = self.P @ self.Cf.T @ np.linalg.inv(self.Cf @ self.P @ self.Cf.T + Rv)
        #: Poles of the estimation error, eigenvalues of ``A_f − L C_f``.
        self.estimator_poles: FloatArray = np.asarray(est_poles)
        require_stable("ObserverLQRAgent (Kalman filter)", self.estimator_poles, discrete=True)
        self.poles: FloatArray = np.concatenate([self.lqr.poles, self.estimator_poles])
        #: Gain on the filter's state: ``K`` on ``ŝ``, and 1 on ``d̂`` when it is compensated, shape (1, n).
        self.Kf: FloatArray = np.zeros((1, n))
        self.Kf[:, :4] = self.K
        if n == 5 and compensate:
            self.Kf[0, 4] = 1.0
        # Eq. 59 as in LQRAgent: the reference enters as K_r r (= K_1 r); with the feed-forward, as in
        # LQRFeedForwardAgent, the gain acts on ẋ − ṙ too.
        self._ref_map = np.zeros((n, 2))
        self._ref_map[0, 0] = self.lqr.K_r / self.K[0, 0]
        if feed_forward:
            self._ref_map[1, 1] = 1.0
        self.last_estimate: FloatArray = np.zeros((0, 4))
        #: The a-posteriori estimate of ``d`` (N) of the last call, one per row; zeros without ``d``.
        self.last_disturbance: FloatArray = np.zeros(0)

    def _initial_state(self, obs: FloatArray) -> State | None:
        s = np.zeros((obs.shape[0], self.n_filter))
        s[:, 0] = obs[:, 0]
        s[:, 2] = obs[:, 1]
        return (s,) if self.mpc is None else (s, *self.mpc.initial_memory(obs[:, 0]))

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        if state is None:  # pragma: no cover - predict always passes a state for stateful agents
            raise RuntimeError("ObserverLQRAgent._control needs a state")
        s_pred = state[0]  # predict has checked its shape against _initial_state's
        innovation = obs[:, :2] - s_pred @ self.Cf.T
        s_post = s_pred + innovation @ self.M.T
        error = s_post - obs[:, 2:] @ self._ref_map.T
        force = -(error @ self.Kf.T)[:, 0]
        memory: State = ()
        if self.mpc is not None:
            # The MPC's law on the same error (it subtracts the reference itself), d̂ compensated after it.
            refs = obs[:, 2:] * np.diag(self._ref_map[:2, :2])
            action, memory = self.mpc.plan(s_post[:, :4], refs[:, 0], refs[:, 1], state[1:])
            force = action * self.max_force - (error[:, 4:] @ self.Kf[0, 4:])
        limit = self.max_force if self.force_limit is None else self.force_limit
        applied = np.clip(force, -limit, limit)
        s_next = s_post @ self.Af.T + applied[:, None] @ self.Bf.T
        self.last_estimate = s_post[:, :4]
        self.last_disturbance = s_post[:, 4] if self.n_filter == 5 else np.zeros(s_post.shape[0])
        return force / self.max_force, (s_next, *memory)

    def as_statespace(self) -> Any:
        r"""The linear (unsaturated) observer-controller at ``dt``, state :math:`\hat z_{k|k-1}`.

        Inputs ``y_x, y_theta, r, r_dot``; output ``a``. With ``Φ = I − M C_f``, the gain
        ``K_f = [K, c]`` on the filter's state (``c = 1`` when ``d̂`` is compensated, else 0) and
        ``A_K = A_f − B_f K_f``: ``A = A_K Φ``, ``B = [A_K M, B_f K_f E]``, ``C = −K_f Φ / F_max``,
        ``D = [−K_f M, K_f E] / F_max``, where ``E`` maps ``[r, ṙ]`` into the state.
        """
        phi = np.eye(self.n_filter) - self.M @ self.Cf
        AK = self.Af - self.Bf @ self.Kf
        KE = self.Kf @ self._ref_map
        A = AK @ phi
        B = np.hstack([AK @ self.M, self.Bf @ KE])
        C = -(self.Kf @ phi) / self.max_force
        D = np.hstack([-(self.Kf @ self.M), KE]) / self.max_force
        return self._statespace(A, B, C, D, self.dt)
