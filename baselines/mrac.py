r"""Model-reference adaptive control by Lyapunov design (paper §5.2.2, Eqs. 42–55)."""

from __future__ import annotations

import copy
from collections.abc import Sequence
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
    check_force_limit,
    check_matrix,
    check_nonnegative,
    check_positive,
    require_stable,
)
from baselines.lqr import LQRAgent
from segway_env import DT, CostWeights, SegwayParams
from segway_env.dynamics import linearize

__all__ = ["DEFAULT_CHANNEL_SCALE", "DEFAULT_GAMMA", "MODIFICATIONS", "TABLE2_RATE", "MRACAgent"]

#: Robustness modifications of the update laws :class:`MRACAgent` offers.
MODIFICATIONS = ("none", "sigma", "projection", "both")
Modification = Literal["none", "sigma", "projection", "both"]
#: Default dimensionless adaptation rate γ (see "Learning rates" in :class:`MRACAgent`), 1/s.
DEFAULT_GAMMA = 5.0
#: Default characteristic sizes of the regressor ``[x, ẋ, θ, θ̇, r]``: m, m/s, rad, rad/s, m.
DEFAULT_CHANNEL_SCALE = (1.0, 1.0, 0.1, 0.5, 1.0)
#: Default dead zone on ``√(eᵀ Q_L e)`` (the cost-weighted model error), √cost.
DEFAULT_DEAD_ZONE = 0.01
#: The paper's learning rate (Table 2), in its units (force in N, state in SI, ``Q_L = I``).
TABLE2_RATE = 5e3


def _sigmoid(z: FloatArray) -> FloatArray:
    return np.asarray(0.5 * (1.0 + np.tanh(0.5 * z)))  # the logistic function, overflow-free


class MRACAgent(ClassicalAgent):
    r"""Direct MRAC of the Segway on the design basis of :class:`LQRAgent` (``Segway-v0``).

    One design basis with ``lqr``, so that ``mrac`` − ``lqr`` measures adaptation alone:

    - **Reference model** (paper Eq. 46, sampled): :math:`s_{m,k+1} = (A_d - B_d K) s_{m,k} + B_d K_r r_k`,
      exactly :class:`LQRAgent`'s nominal closed loop (its ``dlqr`` gain ``K`` on the ZOH model,
      Eq. 59's ``K_r``, no ``ṙ`` feed-forward), started at the first observed state.
    - **Control law** (Eqs. 43, 47): :math:`u = \hat K_x^T s + \hat K_r r - \hat w^T \sigma(N^T s)`,
      with the gains starting at the LQR's, :math:`\hat K_x(0) = -K^T`, :math:`\hat K_r(0) = K_r`:
      the **frozen twin** (``gamma=0``) is the LQR, action for action.
    - **Adaptive law** (Eqs. 54–55), per channel, with ``e = s − s_m`` and ``P`` from
      :math:`A_m^T P + P A_m = -Q_L` (:func:`control.lyap`, :math:`A_m = A - BK`), regressor
      :math:`\varphi = [x, \dot x, \theta, \dot\theta, r]`:

      .. math::

          \dot{\hat\vartheta}_i = -\Gamma_i\, \varphi_i\, \frac{\mathrm{dz}(e)\; e^T P B}
          {1 + \kappa \sum_j (\varphi_j / d_j)^2},
          \qquad \Gamma_i = \gamma\, F_{max}^2 / d_i^2,

      integrated once per period (Euler), the force held over it.

    Unit-consistent rates
    ---------------------
    ``d = channel_scale`` are the characteristic sizes of the regressor (default 1 m, 1 m/s,
    0.1 rad, 0.5 rad/s, 1 m) and ``Q_L`` defaults to the env's cost weights, so ``γ`` (default 5,
    1/s) is a dimensionless rate: in the normalised action ``a = F / F_max`` and the normalised
    regressor ``φ_i / d_i`` every channel adapts alike. The paper's scalar Γ with ``Q_L = I``
    mixes units: in the θ channel a rate 100× smaller in these terms, so the balancing gains,
    where the rider-mass error sits (the gravity column of ``A``), barely moved. In the paper's
    units the defaults are Γ = 5·500²/dᵢ² = 1.25·10⁶ N²·s per m² (x, ẋ, r), 1.25·10⁸ (θ) and
    5·10⁶ (θ̇). **Table 2** (Γ_x = Γ_r = 5·10³ on every channel, ``Q_L = I``, pure gradient) is
    :meth:`paper_table2`; ``gamma_x`` / ``gamma_r`` set rates in the paper's units directly.

    Robustness (Ioannou & Sun, *Robust Adaptive Control*, 1996, Ch. 8; Lavretsky & Wise,
    *Robust and Adaptive Control*, 2013, Ch. 11)
    ---------------------------------------------------------------------------------------
    - normalised gradient, ``κ = normalization`` (default 1): a large regressor (a 1 m step, a
      fast transient) does not make the update large;
    - dead zone on :math:`\|e\|_{Q_L} = \sqrt{e^T Q_L e}` (``dead_zone``, default 0.01, about
      1 cm of position error), continuous at its edge: sensor noise and small model errors do not
      adapt;
    - ``modification`` (default ``"both"``): σ-modification towards the design gains (``sigma``,
      1/s) and a per-gain projection onto :math:`|\hat\vartheta_i - \hat\vartheta_i(0)| \le
      \rho\,\max(|\hat\vartheta_i(0)|, 1)` (``projection_radius`` ρ, default 0.1); ``"sigma"``,
      ``"projection"`` or ``"none"`` keep one or neither.

    Measured on the benchmark scenarios (8 seeds unless noted, ``γ = 5``): with ``ρ = 0.5`` the
    ``rough-terrain`` bumps drive the gains far enough to drop 4 of 8 riders (the frozen twin:
    none); with ``ρ = 0.1`` none falls and the cost is 1.58× lower than the frozen twin's. At
    ``γ = 20`` the 40 ms ``delay`` scenario costs 5.7× the frozen twin (ρ = 0.1; no fall),
    at ``γ = 5`` 1.007×. Adaptation gain ``J_frozen / J_adaptive`` on ``mass-sweep`` (1 seed):
    step 1.022 (40 kg), 1.071 (160 kg); 1 rad/s sine 1.005 (40 kg), 0.967 (160 kg); on
    ``mass-step`` (4 seeds) 1.021 (cargo off), 0.970 (cargo on). Where it is below 1 the heavier
    plant tracks the sine better than the lagging reference model, and following the model
    costs more in ``J`` (MRAC minimises the model error, not ``J``).

    Actuator saturation (option ``force_limit``)
    --------------------------------------------
    The reference model is *hedged* (pseudo-control hedging, Johnson & Calise 2000): it is
    advanced with the force shortfall ``clip(u) − u`` as an extra input through ``B_d``, so
    saturation does not show up in ``e``. The clip is at ``max_force`` unless the agent is told
    a lower actuator limit ``force_limit`` N.

    Linear view
    -----------
    :meth:`as_statespace` returns the controller **frozen at its initial gains**,
    ``a = (−K s + K_r r) / max_force`` at ``dt``: :class:`LQRAgent`'s controller; its closed loop
    around the ZOH plant has exactly the reference model's poles.

    Parameters
    ----------
    params, max_force, dt, weights
        Nominal model, force scale (N), control period (s), weights of the LQR design.
    gamma : float
        Dimensionless adaptation rate γ, 1/s (0: the frozen twin).
    channel_scale : 5 floats
        Sizes ``d`` of the regressor channels ``[x m, ẋ m/s, θ rad, θ̇ rad/s, r m]``.
    gamma_x, gamma_r : float or 4 floats, float, optional
        Rates in the paper's units (N²·s per unit²), overriding ``gamma`` for those channels.
    lyapunov_Q : array_like, optional
        ``Q_L``, 4×4 positive definite (default: the cost weights ``weights.state_matrix``).
    normalization : float
        ``κ`` of the normalised gradient (0: unnormalised).
    dead_zone : float
        Dead zone on ``√(eᵀ Q_L e)`` (0: none).
    modification : {"both", "sigma", "projection", "none"}
        Robustness modification of the laws.
    sigma : float
        Leakage rate of the σ-modification, 1/s.
    projection_radius : float
        Relative radius ρ of the per-gain projection.
    hidden_units, gamma_w, seed
        Width, learning rate and seed of the optional neural element of Eq. 45 (0: left out).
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
        gamma: float = DEFAULT_GAMMA,
        channel_scale: Sequence[float] = DEFAULT_CHANNEL_SCALE,
        gamma_x: float | Sequence[float] | None = None,
        gamma_r: float | None = None,
        lyapunov_Q: ArrayLike | None = None,
        normalization: float = 1.0,
        dead_zone: float = DEFAULT_DEAD_ZONE,
        modification: Modification = "both",
        sigma: float = 0.1,
        projection_radius: float = 0.1,
        hidden_units: int = 0,
        gamma_w: float = 5e4,
        seed: int = 0,
        force_limit: float | None = None,
    ) -> None:
        super().__init__(max_force=max_force, dt=dt)
        self.lqr = LQRAgent(params=params, max_force=max_force, dt=dt, weights=weights)
        self.params, self.weights = self.lqr.params, self.lqr.weights
        scale = np.asarray(channel_scale, dtype=np.float64)
        if scale.shape != (5,) or not np.all(np.isfinite(scale)) or np.any(scale <= 0.0):
            raise ValueError(
                "channel_scale must be 5 finite sizes > 0 of the regressor [x m, ẋ m/s, θ rad, θ̇ rad/s, r m], "
                f"got {channel_scale!r}; e.g. channel_scale={DEFAULT_CHANNEL_SCALE}"
            )
        self.channel_scale = scale
        self.gamma = check_nonnegative("gamma", gamma, "(1/s, dimensionless rate)")
        rates = self.gamma * self.max_force**2 / scale**2
        if gamma_x is not None:
            gx = (
                np.broadcast_to(np.asarray(gamma_x, dtype=np.float64), (4,)).copy()
                if np.ndim(gamma_x) == 0
                else (np.asarray(gamma_x, dtype=np.float64))
            )
            if gx.shape != (4,):
                raise ValueError(f"gamma_x must be one rate or 4 (x, ẋ, θ, θ̇), got {gamma_x!r}")
            for i, g in enumerate(gx):
                check_nonnegative(f"gamma_x[{i}]", float(g), "(N²·s per unit²)")
            rates[:4] = gx
        if gamma_r is not None:
            rates[4] = check_nonnegative("gamma_r", gamma_r, "(N²·s per m²)")
        #: Per-channel learning rates Γ = diag(Γ_x, Γ_r) in the paper's units, shape (5,).
        self.rates: FloatArray = rates
        self.gamma_w = check_nonnegative("gamma_w", gamma_w, "(N·s)")
        if modification not in MODIFICATIONS:
            raise ValueError(f"modification must be one of {MODIFICATIONS}, got {modification!r}")
        self.modification: Modification = modification
        self.sigma = check_nonnegative("sigma", sigma, "1/s")
        self.projection_radius = check_positive("projection_radius", projection_radius, "(relative)")
        self.normalization = check_nonnegative("normalization", normalization, "(dimensionless)")
        self.dead_zone = check_nonnegative("dead_zone", dead_zone, "(√cost)")
        if isinstance(hidden_units, bool) or not isinstance(hidden_units, (int, np.integer)) or hidden_units < 0:
            raise ValueError(f"hidden_units must be an integer >= 0, got {hidden_units!r}; 0 disables Eq. 45")
        self.hidden_units = int(hidden_units)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise TypeError(f"seed must be an integer, got {seed!r}")

        #: Actuator limit the reference model is hedged against, N (``max_force`` unless told a lower one).
        self.force_limit = check_force_limit(force_limit, self.max_force)
        self.A, self.B = linearize(self.params)
        #: Baseline gain, :class:`LQRAgent`'s ``dlqr`` gain, N per unit of ``[m, m/s, rad, rad/s]``, shape (1, 4).
        self.K: FloatArray = self.lqr.K
        Ad, Bd = self.lqr.Ad, self.lqr.Bd
        self._Amd: FloatArray = Ad - Bd @ self.K
        self._Bmd: FloatArray = (Bd * self.lqr.K_r)[:, 0]
        self._Bhd: FloatArray = Bd[:, 0]
        #: Reference-model poles, eig(Ad − Bd K) (z-plane): :class:`LQRAgent`'s closed loop.
        self.poles: NDArray[np.complex128] = np.asarray(np.linalg.eigvals(self._Amd), dtype=np.complex128)
        require_stable("MRACAgent (reference model Ad − Bd K)", self.poles, discrete=True)
        self.Am: FloatArray = self.A - self.B @ self.K
        require_stable("MRACAgent (A − BK)", np.linalg.eigvals(self.Am), discrete=False)
        self.lyapunov_Q = check_matrix(
            "lyapunov_Q", self.weights.state_matrix if lyapunov_Q is None else lyapunov_Q, (4, 4), symmetric="pd"
        )
        #: Solution of ``A_mᵀ P + P A_m = −Q_L`` (``A_m = A − BK``), shape (4, 4).
        self.P: FloatArray = np.asarray(control.lyap(self.Am.T, self.lyapunov_Q))
        self._PB = (self.P @ self.B)[:, 0]
        #: Initial (matching) gains: ``K̂_x(0) = −K`` (4,), ``K̂_r(0) = K_r``, the LQR's.
        self.kx0: FloatArray = -self.K[0].copy()
        self.kr0 = float(self.lqr.K_r)
        rng = np.random.default_rng(seed)
        #: Fixed hidden layer ``N`` of Eq. 45, shape (4, hidden_units), scaled to unit pre-activations.
        self.hidden: FloatArray = (
            rng.normal(0.0, 1.0, size=(4, self.hidden_units)) / np.array([1.0, 1.0, 0.2, 1.0])[:, None]
        )

    def frozen_twin(self) -> MRACAgent:
        """The same agent with adaptation switched off (every rate 0): action for action :class:`LQRAgent`.

        ``J(frozen twin) / J(self)`` is the adaptation gain the leaderboard reports (:mod:`eval.adaptation`).
        """
        twin = copy.copy(self)
        twin.rates = np.zeros_like(self.rates)
        twin.gamma = 0.0
        twin.gamma_w = 0.0
        return twin

    @classmethod
    def paper_table2(cls, **kwargs: Any) -> MRACAgent:
        """The paper's Table 2 setting: Γ_x = Γ_r = 5·10³ on every channel, ``Q_L = I``, the pure
        gradient (no normalisation, no dead zone, no modification); other arguments pass through."""
        table2: dict[str, Any] = {
            "gamma_x": TABLE2_RATE,
            "gamma_r": TABLE2_RATE,
            "lyapunov_Q": np.eye(4),
            "normalization": 0.0,
            "dead_zone": 0.0,
            "modification": "none",
        }
        return cls(**{**table2, **kwargs})

    def _initial_state(self, obs: FloatArray) -> State | None:
        n = obs.shape[0]
        return (
            obs[:, :4].copy(),
            np.tile(self.kx0, (n, 1)),
            np.full((n, 1), self.kr0),
            np.zeros((n, self.hidden_units)),
        )

    def _project(self, value: FloatArray, center: FloatArray, size: FloatArray) -> FloatArray:
        """Per-gain projection onto ``|θ̂_i − θ̂_i(0)| ≤ projection_radius · max(|θ̂_i(0)|, 1)``."""
        radius = self.projection_radius * np.maximum(np.abs(size), 1.0)
        return np.asarray(np.clip(value, center - radius, center + radius))

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        if state is None:  # pragma: no cover - predict always passes a state for stateful agents
            raise RuntimeError("MRACAgent._control needs a state")
        s_m, kx, kr, w = state
        s, r = obs[:, :4], obs[:, 4:5]
        e = s - s_m
        ePB = e @ self._PB  # (n,)
        # Dead zone on the Lyapunov-weighted error, continuous at its edge.
        if self.dead_zone > 0.0:
            size = np.sqrt(np.einsum("ni,ij,nj->n", e, self.lyapunov_Q, e))
            ePB = ePB * np.clip(1.0 - self.dead_zone / np.maximum(size, 1e-300), 0.0, None)
        phi_x = np.hstack([s, r])  # regressor of (K̂_x, K̂_r), (n, 5)
        norm = 1.0 + self.normalization * np.sum((phi_x / self.channel_scale) ** 2, axis=1)
        grad = -(self.rates * phi_x) * (ePB / norm)[:, None]
        phi = _sigmoid(s @ self.hidden)  # (n, h)
        dw = self.gamma_w * phi * (ePB / norm)[:, None]
        dkx, dkr = grad[:, :4], grad[:, 4:]
        if self.modification in ("sigma", "both"):
            dkx = dkx - self.sigma * (kx - self.kx0)
            dkr = dkr - self.sigma * (kr - self.kr0)
            dw = dw - self.sigma * w
        kx = kx + self.dt * dkx
        kr = kr + self.dt * dkr
        w = w + self.dt * dw
        if self.modification in ("projection", "both"):
            kx = self._project(kx, self.kx0[None, :], self.kx0)
            kr = self._project(kr, np.array([[self.kr0]]), np.array([self.kr0]))
            if self.hidden_units:
                w = self._project(w, np.zeros((1, self.hidden_units)), np.full(self.hidden_units, 0.1 * self.max_force))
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
        return self._statespace(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((1, 0)), D / self.max_force, self.dt)
