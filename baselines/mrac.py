r"""Model-reference adaptive control by Lyapunov design (paper §5.2.2, Eqs. 42–55)."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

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
    check_nonnegative,
    check_params,
    check_positive,
    check_weights,
    require_stable,
)
from segway_env import DT, CostWeights, SegwayParams
from segway_env.dynamics import linearize

__all__ = ["MODIFICATIONS", "MRACAgent"]

#: Robustness modifications of the update laws :class:`MRACAgent` offers.
MODIFICATIONS = ("none", "sigma", "projection")
Modification = Literal["none", "sigma", "projection"]


def _sigmoid(z: FloatArray) -> FloatArray:
    return np.asarray(0.5 * (1.0 + np.tanh(0.5 * z)))  # the logistic function, overflow-free


class MRACAgent(ClassicalAgent):
    r"""Direct MRAC of the Segway, designed on the nominal rider, running on ``Segway-v0``.

    Plant model (paper Eq. 42): :math:`\dot s = A s + B (u + f(s))` with the nominal ``A, B``
    (corrected Eq. 12), the force ``u`` in N and matched uncertainty ``f``. Reference model
    (Eq. 46): :math:`\dot s_m = A_m s_m + B_m r` with :math:`A_m = A - BK` (``K`` the continuous
    LQR gain for the env's weights, :func:`control.lqr`) and :math:`B_m = B K_1`, so that
    :math:`s_m \to [r, 0, 0, 0]` for a constant ``r`` (``K_1`` is the position gain, see
    :class:`baselines.LQRAgent` on Eq. 59). Control law (Eqs. 43, 47):

    .. math::

        u = \hat K_x^T s + \hat K_r r - u_{ad}, \qquad u_{ad} = \hat w^T \sigma(N^T s)\ \text{(Eq. 45, optional)},

    with the update laws (Eqs. 54–55, and the matching one for ``w``), ``e = s − s_m`` (Eq. 52) and
    ``P`` the solution of :math:`A_m^T P + P A_m = -Q_L` (:func:`control.lyap`):

    .. math::

        \dot{\hat K}_x = -\Gamma_x s\, e^T P B, \qquad \dot{\hat K}_r = -\Gamma_r r\, e^T P B,
        \qquad \dot{\hat w} = \Gamma_w \sigma(N^T s)\, e^T P B .

    The gains start at the matching values of Eqs. 49–50 for the nominal plant,
    :math:`\hat K_x(0) = -K^T`, :math:`\hat K_r(0) = K_1`, and ``s_m(0)`` at the first observed
    state, so at the nominal rider ``e ≡ 0`` in the linear regime and nothing adapts. For another
    rider mass the matching condition does not hold exactly (the mass changes both columns of
    ``B``, not only its scale), so adaptation reduces ``e`` rather than cancelling it.

    Scaling of the learning rates
    -----------------------------
    The update laws are written for the force in N and the state in SI units, as in the paper,
    with ``Q_L = I``. Measured on the nonlinear env (``tests/baselines/test_tracking.py``):

    ==========================  =========================  =====================  ==================
    :math:`\Gamma_x = \Gamma_r`  2 % settling, 1 m step,     worst ``|x − x_m|``,    1 m step with an
                                40 / 100 / 160 kg           last 2 s of a 1 rad/s   actuation delay of
                                                            sine, 40 kg             3 / 4 / 5 periods
    ==========================  =========================  =====================  ==================
    5·10³ (Table 2)             5.33 / 2.87 / 3.82 s        14 cm                   up / up / up
    5·10⁴ (default)             4.33 / 2.86 / 3.16 s        7 cm                    up / up / up
    5·10⁵                       2.83 / 2.86 / 2.89 s        0.3 cm                  falls / falls / falls
    LQRAgent (no adaptation)    5.74 / 2.87 / 4.16 s        —                       up / up / up
    ==========================  =========================  =====================  ==================

    Table 2's rates are stable but barely adapt in this scaling (gains move by about 0.1 % over
    an episode). Γ = 5·10⁵ makes the step response practically independent of the rider mass
    and shows the paper's convergence to the reference model (``segway-paper`` uses it for
    Figs. 15–16), but a 30 ms actuation delay destabilises it — the classic fragility of
    high-gain adaptation to unmodelled dynamics (Rohrs et al. 1985). The default Γ = 5·10⁴
    (Table 2 × 10) adapts visibly and survives the evaluator's 40 ms delay. Written for the
    normalised action ``a = F / max_force`` instead, the same adaptation needs rates
    ``Γ / max_force²`` (0.2 for the default): a rate copied from the paper into that scaling
    changes by a factor of 2.5·10⁵.

    Sampled-data implementation
    ---------------------------
    The design is continuous; in the env it runs once per period ``dt``: the reference model is
    advanced by its exact ZOH discretisation with ``r`` held, the gains by an Euler step of the
    update laws, and the force is held over the period.

    Robustness modifications (option ``modification``)
    --------------------------------------------------
    - ``"none"``: the pure laws of Eqs. 54–55. With sensor noise or unmatched dynamics the gains
      can drift without bound (parameter drift, Rohrs et al. 1985).
    - ``"sigma"``: σ-modification towards the design gains (Ioannou & Kokotović 1983; Ioannou &
      Sun, *Robust Adaptive Control*, 1996, §8.4.1): each law gets ``−sigma · (θ̂ − θ̂(0))``
      added, ``sigma`` in 1/s. It bounds the gains at the price of a small residual error.
    - ``"projection"``: after every update each gain block is projected back onto the ball
      ``‖θ̂ − θ̂(0)‖ ≤ projection_radius · max(‖θ̂(0)‖, 1)`` (Lavretsky & Wise, *Robust and
      Adaptive Control*, 2013, §11.4; a discrete-time radial projection).

    Actuator saturation (option ``force_limit``)
    --------------------------------------------
    When the commanded force exceeds what the actuator gives, the plant falls behind the
    reference model for a reason no gain can fix, and the laws wind the gains up. The reference
    model is therefore *hedged* (pseudo-control hedging, Johnson & Calise 2000; Lavretsky & Wise
    2013, §12): it is advanced with the force shortfall ``clip(u) − u`` as an extra input through
    ``B``, so saturation does not show up in ``e``. The clip is at ``max_force`` (the env's own)
    unless the agent is told a lower actuator limit ``force_limit`` N. Measured with the env's
    ``force_limit=175``, seeds 0–5: without being told, seed 0 falls; told ``force_limit=175.0``,
    none does.

    Linear view
    -----------
    :meth:`as_statespace` returns the controller **frozen at its initial gains**,
    ``u = −K s + K_1 r`` (the neural term is zero at ``ŵ = 0``): a static, continuous-time gain
    from ``[x, ẋ, θ, θ̇, r, ṙ]`` to ``a``; the closed loop around :func:`segway_env.dynamics.linearize`
    then has exactly the reference model's poles, eig(A_m).

    Measured (``tests/baselines/test_tracking.py``)
    ------------------------------------------------
    1 m step from rest: 2 % settling time 2.86 s at the nominal rider, 2.78–4.33 s across
    40–160 kg (the frozen LQR: 2.87–5.74 s), steady-state error below 2 mm; never falls for
    40–160 kg on steps or on the 1 m, 1 rad/s sine. Known failure: with the actuator saturated at
    175 N and the agent not told so, the adaptation winds up and the rider falls where the
    LQR does not (seed 0 of seeds 0–5; the agent cannot see the applied force; see ``force_limit``). Over 60 s of noisy sensors the gains stay within 2 % of the
    design without modification and return to within 1 % with σ-modification.

    Parameters
    ----------
    params, max_force, dt, weights
        Nominal model, force scale (N), control period (s), weights of the baseline LQR.
    gamma_x, gamma_r : float
        Learning rates :math:`\Gamma_x, \Gamma_r` (Table 2: 5·10³; default 5·10⁴), in the scaling above.
    lyapunov_Q : array_like, optional
        ``Q_L`` of the Lyapunov equation, 4×4 positive definite (default identity).
    modification : {"none", "sigma", "projection"}
        Robustness modification of the laws (default ``"sigma"``).
    sigma : float
        Leakage rate of the σ-modification, 1/s.
    projection_radius : float
        Relative radius of the projection.
    hidden_units : int
        Width of the neural adaptive element of Eq. 45; 0 (default) leaves it out.
    gamma_w : float
        Learning rate of the neural weights.
    seed : int
        Seed of the fixed random hidden layer ``N`` (drawn once from ``numpy.random.default_rng``).
    force_limit : float, optional
        Actuator limit the reference model is hedged against, N (default ``max_force``).
    """

    env_id: ClassVar[str] = "Segway-v0"
    name: ClassVar[str] = "MRAC"
    obs_names: ClassVar[tuple[str, ...]] = STATE_OBS_NAMES

    def __init__(
        self,
        *,
        params: SegwayParams | None = None,
        max_force: float = DEFAULT_MAX_FORCE,
        dt: float = DT,
        weights: CostWeights | None = None,
        gamma_x: float = 5e4,
        gamma_r: float = 5e4,
        lyapunov_Q: ArrayLike | None = None,
        modification: Modification = "sigma",
        sigma: float = 0.1,
        projection_radius: float = 0.5,
        hidden_units: int = 0,
        gamma_w: float = 5e4,
        seed: int = 0,
        force_limit: float | None = None,
    ) -> None:
        super().__init__(max_force=max_force, dt=dt)
        self.params = check_params(params)
        self.weights = check_weights(weights)
        self.gamma_x = check_positive("gamma_x", gamma_x, "(N·s per unit²)")
        self.gamma_r = check_positive("gamma_r", gamma_r, "(N·s per m²)")
        self.gamma_w = check_positive("gamma_w", gamma_w, "(N·s)")
        if modification not in MODIFICATIONS:
            raise ValueError(f"modification must be one of {MODIFICATIONS}, got {modification!r}")
        self.modification: Modification = modification
        self.sigma = check_nonnegative("sigma", sigma, "1/s")
        self.projection_radius = check_positive("projection_radius", projection_radius, "(relative)")
        if isinstance(hidden_units, bool) or not isinstance(hidden_units, (int, np.integer)) or hidden_units < 0:
            raise ValueError(f"hidden_units must be an integer >= 0, got {hidden_units!r}; 0 disables Eq. 45")
        self.hidden_units = int(hidden_units)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise TypeError(f"seed must be an integer, got {seed!r}")

        #: Actuator limit the reference model is hedged against, N (``max_force`` unless told a lower one).
        self.force_limit = (
            self.max_force
            if force_limit is None
            else min(check_positive("force_limit", force_limit, "N"), self.max_force)
        )
        Q = self.weights.state_matrix
        R = self.weights.input_matrix(self.max_force)
        self.A, self.B = linearize(self.params)
        K, _, _ = control.lqr(self.A, self.B, Q, R)
        #: Baseline (continuous LQR) gain, N per unit of ``[m, m/s, rad, rad/s]``, shape (1, 4).
        self.K: FloatArray = np.asarray(K)
        self.Am: FloatArray = self.A - self.B @ self.K
        self.Bm: FloatArray = self.B * self.K[0, 0]
        #: Reference-model poles, eig(A_m), rad/s.
        self.poles: NDArray[np.complex128] = np.asarray(np.linalg.eigvals(self.Am), dtype=np.complex128)
        require_stable("MRACAgent (reference model A_m = A − BK)", self.poles, discrete=False)
        self.lyapunov_Q = check_matrix(
            "lyapunov_Q", np.eye(4) if lyapunov_Q is None else lyapunov_Q, (4, 4), symmetric="pd"
        )
        #: Solution of ``A_mᵀ P + P A_m = −Q_L``, shape (4, 4).
        self.P: FloatArray = np.asarray(control.lyap(self.Am.T, self.lyapunov_Q))
        self._PB = (self.P @ self.B)[:, 0]
        ref = control.c2d(control.ss(self.Am, self.Bm, np.eye(4), np.zeros((4, 1))), self.dt, method="zoh")
        self._Amd, self._Bmd = np.asarray(ref.A), np.asarray(ref.B)[:, 0]
        hedge = control.c2d(control.ss(self.Am, self.B, np.eye(4), np.zeros((4, 1))), self.dt, method="zoh")
        self._Bhd = np.asarray(hedge.B)[:, 0]
        #: Initial (matching) gains: ``K̂_x(0) = −Kᵀ`` (4,), ``K̂_r(0) = K_1``.
        self.kx0: FloatArray = -self.K[0].copy()
        self.kr0 = float(self.K[0, 0])
        rng = np.random.default_rng(seed)
        #: Fixed hidden layer ``N`` of Eq. 45, shape (4, hidden_units), scaled to unit pre-activations.
        self.hidden: FloatArray = (
            rng.normal(0.0, 1.0, size=(4, self.hidden_units)) / np.array([1.0, 1.0, 0.2, 1.0])[:, None]
        )

    def _initial_state(self, obs: FloatArray) -> State | None:
        n = obs.shape[0]
        return (
            obs[:, :4].copy(),
            np.tile(self.kx0, (n, 1)),
            np.full((n, 1), self.kr0),
            np.zeros((n, self.hidden_units)),
        )

    def _project(self, value: FloatArray, center: FloatArray, scale: float) -> FloatArray:
        radius = self.projection_radius * max(scale, 1.0)
        dev = value - center
        norm = np.linalg.norm(dev, axis=1, keepdims=True)
        factor = np.where(norm > radius, radius / np.maximum(norm, 1e-300), 1.0)
        return np.asarray(center + dev * factor)

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        if state is None:  # pragma: no cover - predict always passes a state for stateful agents
            raise RuntimeError("MRACAgent._control needs a state")
        s_m, kx, kr, w = state
        s, r = obs[:, :4], obs[:, 4:5]
        e = s - s_m
        ePB = e @ self._PB  # (n,)
        phi = _sigmoid(s @ self.hidden)  # (n, h)
        dkx = -self.gamma_x * s * ePB[:, None]
        dkr = -self.gamma_r * r * ePB[:, None]
        dw = self.gamma_w * phi * ePB[:, None]
        if self.modification == "sigma":
            dkx = dkx - self.sigma * (kx - self.kx0)
            dkr = dkr - self.sigma * (kr - self.kr0)
            dw = dw - self.sigma * w
        kx = kx + self.dt * dkx
        kr = kr + self.dt * dkr
        w = w + self.dt * dw
        if self.modification == "projection":
            kx = self._project(kx, self.kx0[None, :], float(np.linalg.norm(self.kx0)))
            kr = self._project(kr, np.array([[self.kr0]]), abs(self.kr0))
            if self.hidden_units:
                w = self._project(w, np.zeros((1, self.hidden_units)), 0.1 * self.max_force)
        force = np.sum(kx * s, axis=1) + kr[:, 0] * r[:, 0] - np.sum(w * phi, axis=1)
        s_m_next = s_m @ self._Amd.T + r * self._Bmd[None, :]
        # Pseudo-control hedging: the reference model is told the force the actuator could not give.
        shortfall = np.clip(force, -self.force_limit, self.force_limit) - force
        s_m_next = s_m_next + shortfall[:, None] * self._Bhd[None, :]
        return force / self.max_force, (s_m_next, kx, kr, w)

    def as_statespace(self) -> Any:
        """The controller frozen at its initial gains: static, continuous, ``a = (−K s + K_1 r) / max_force``."""
        D = np.zeros((1, 6))
        D[0, :4] = self.kx0
        D[0, 4] = self.kr0
        return self._statespace(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((1, 0)), D / self.max_force, 0)
