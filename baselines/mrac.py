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

__all__ = [
    "DEFAULT_CHANNEL_SCALE",
    "DEFAULT_GAMMA",
    "DEFAULT_SATURATION_THRESHOLD",
    "MODIFICATIONS",
    "TABLE2_RATE",
    "MRACAgent",
]

#: Robustness modifications of the update laws :class:`MRACAgent` offers.
MODIFICATIONS = ("none", "sigma", "projection", "both")
Modification = Literal["none", "sigma", "projection", "both"]
#: Default dimensionless adaptation rate γ (see "Learning rates" in :class:`MRACAgent`), 1/s.
DEFAULT_GAMMA = 1.0
#: Default characteristic sizes of the regressor ``[x, ẋ, θ, θ̇, r]``: m, m/s, rad, rad/s, m.
DEFAULT_CHANNEL_SCALE = (1.0, 1.0, 0.1, 0.5, 1.0)
#: Default dead zone on ``√(eᵀ Q_L e)`` (the cost-weighted model error), √cost.
DEFAULT_DEAD_ZONE = 0.003
#: The paper's learning rate (Table 2), in its units (force in N, state in SI, ``Q_L = I``).
TABLE2_RATE = 5e3
#: Default force shortfall, N, above which :class:`MRACAgent` takes the actuator for saturated (see "Actuator saturation").
DEFAULT_SATURATION_THRESHOLD = 100.0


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

    Unit-consistent rates and the Lyapunov weight
    ---------------------------------------------
    ``d = channel_scale`` are the characteristic sizes of the regressor (default 1 m, 1 m/s,
    0.1 rad, 0.5 rad/s, 1 m), so ``γ`` (default 1, 1/s) is a dimensionless rate: in the normalised
    action ``a = F / F_max`` and the normalised regressor ``φ_i / d_i`` every channel adapts alike.
    In the paper's units the defaults are Γ = 1·500²/dᵢ² = 2.5·10⁵ N²·s per m² (x, ẋ, r), 2.5·10⁷
    (θ) and 10⁶ (θ̇). ``Q_L`` defaults to :math:`Q + K^T R K` of the env's cost weights
    (``R = effort / max_force²``), so that :math:`e^T P e` is the cost-to-go of the LQR policy on
    the model error and :math:`B^T P` is, to 7–11 % per channel, the LQR gain direction
    :math:`R K` (it would be exact for the continuous-time LQR gain; ``K`` is the ``dlqr`` one):
    the adaptive law corrects the model error along the LQR's own action. With ``Q_L = Q``,
    :math:`B^T P` points elsewhere than :math:`R K` (least in θ): each push of ``push`` drives
    the θ and θ̇ gains down and the x, ẋ gains up, a weaker balance, which the cost-to-go weight
    avoids.
    The paper's scalar Γ with ``Q_L = I`` mixes units: in the θ channel a rate 100× smaller in
    these terms, so the balancing gains, where the rider-mass error sits (the gravity column of
    ``A``), barely moved. **Table 2** (Γ_x = Γ_r = 5·10³ on every channel, ``Q_L = I``, pure
    gradient) is :meth:`paper_table2`; in the units of ``γ`` (``Γ_i d_i² / F_max²``) it is 0.02 /s on
    x, ẋ, r, 2·10⁻⁴ on θ and 5·10⁻³ on θ̇; ``gamma_x`` / ``gamma_r`` set rates in the paper's units
    directly, ``lyapunov_Q`` another weight.

    Robustness (Ioannou & Sun, *Robust Adaptive Control*, 1996, Ch. 8; Lavretsky & Wise,
    *Robust and Adaptive Control*, 2013, Ch. 11)
    ---------------------------------------------------------------------------------------
    - normalised gradient, ``κ = normalization`` (default 1): a large regressor (a 1 m step, a
      fast transient) does not make the update large;
    - dead zone on :math:`\|e\|_{Q_L} = \sqrt{e^T Q_L e}` (``dead_zone``, default 0.003),
      continuous at its edge: sensor noise and tiny model errors do not adapt (a much wider zone
      keeps the adaptation off on the slow sines, where the tracking error stays small);
    - ``modification`` (default ``"both"``): σ-modification towards the design gains (``sigma``,
      1/s) and a per-gain projection onto :math:`|\hat\vartheta_i - \hat\vartheta_i(0)| \le
      \rho\,\max(|\hat\vartheta_i(0)|, 1)` (``projection_radius`` ρ, default 0.1); ``"sigma"``,
      ``"projection"`` or ``"none"`` keep one or neither.

    Where the adaptation helps, and where it does not
    -------------------------------------------------
    The board's adaptation table (:mod:`eval.adaptation`, ``J_frozen / J_adaptive`` per condition)
    has the numbers. On the 1 m step of ``mass-sweep`` the adaptation pays at every off-nominal
    mass. On the slow sine it can cost a heavy rider ``J``, and that is not a tuning defect: the
    adaptation does what MRAC is for, it makes every rider follow the reference model, and a
    heavier rider under the frozen LQR gain follows the sine *better* than that lagging model, so
    following the model costs ``J``. The benchmark fixes the reference model to the LQR's closed
    loop, so that cost stays. The rate is capped by the 40 ms ``delay``: there the nominal rider
    has only unmodelled dynamics, and the faster the adaptation the more it chases them, while
    the step gains grow little with ``γ`` (the shortfall estimate below also reads the delayed
    force as a shortfall wherever it lags the force asked for by more than the threshold, and
    does not adapt there).

    Actuator saturation (pseudo-control hedging and an adaptation freeze)
    --------------------------------------------------------------------
    The reference model is *hedged* (pseudo-control hedging, Johnson & Calise 2000): it is
    advanced with the force shortfall (the force the actuator gave minus the force asked for) as
    an extra input through ``B_d``, so saturation does not show up in ``e``; and the adaptive laws
    are frozen (gradient and neural update 0, the σ-leakage kept) in every period with a
    shortfall, so the gains never adapt on an error the actuator made. The shortfall is known where the agent is told the limit (``force_limit`` N; ``max_force``
    by default, the env's own clip). Where it is not told (no agent is told the 175 N of the
    ``saturation`` scenario) it is **estimated from the state response**: the one-period residual of
    the nominal model, :math:`s_k - A_d s_{k-1} - B_d F_{k-1}`, read along ``B_d`` by least squares,
    counts as a shortfall of the period ``k − 1`` when it exceeds ``saturation_threshold`` N and
    opposes the force asked for (a limit takes force away, it never adds any); the reference model
    is then corrected by ``B_d`` times it, one period late, and the laws do not adapt at ``k``. A
    rider mass off the design or a push also leaves a residual along ``B_d``; the threshold keeps
    those below the gate, and a wrongly gated period only slows the adaptation (the control law
    never uses the reference model), i.e. moves the agent towards its frozen twin.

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
        ``Q_L``, 4×4 positive definite (default :math:`Q + K^T R K` of ``weights``: the LQR's cost-to-go).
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
    saturation_threshold : float or None
        Estimated force shortfall, N, from which a period counts as saturated (default 100;
        ``None``: no estimate, only the known ``force_limit`` is hedged).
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
        saturation_threshold: float | None = DEFAULT_SATURATION_THRESHOLD,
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
        #: Estimated force shortfall above which the actuator counts as saturated, N (``None``: never estimated).
        self.saturation_threshold = (
            None
            if saturation_threshold is None
            else check_positive("saturation_threshold", saturation_threshold, "N (or None to switch it off)")
        )
        self.A, self.B = linearize(self.params)
        #: Baseline gain, :class:`LQRAgent`'s ``dlqr`` gain, N per unit of ``[m, m/s, rad, rad/s]``, shape (1, 4).
        self.K: FloatArray = self.lqr.K
        Ad, Bd = self.lqr.Ad, self.lqr.Bd
        self._Amd: FloatArray = Ad - Bd @ self.K
        self._Bmd: FloatArray = (Bd * self.lqr.K_r)[:, 0]
        self._Bhd: FloatArray = Bd[:, 0]
        self._Ad: FloatArray = Ad
        #: Least-squares readout of a force from a one-period state residual along ``B_d``, N per state unit.
        self._force_readout: FloatArray = self._Bhd / float(self._Bhd @ self._Bhd)
        #: Reference-model poles, eig(Ad − Bd K) (z-plane): :class:`LQRAgent`'s closed loop.
        self.poles: NDArray[np.complex128] = np.asarray(np.linalg.eigvals(self._Amd), dtype=np.complex128)
        require_stable("MRACAgent (reference model Ad − Bd K)", self.poles, discrete=True)
        self.Am: FloatArray = self.A - self.B @ self.K
        require_stable("MRACAgent (A − BK)", np.linalg.eigvals(self.Am), discrete=False)
        #: ``Q + Kᵀ R K`` of the cost weights (``R = effort / max_force²``): with it ``eᵀ P e`` is the LQR's cost-to-go.
        self.cost_to_go_Q: FloatArray = self.weights.state_matrix + (self.weights.effort / self.max_force**2) * (
            self.K.T @ self.K
        )
        self.lyapunov_Q = check_matrix(
            "lyapunov_Q", self.cost_to_go_Q if lyapunov_Q is None else lyapunov_Q, (4, 4), symmetric="pd"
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
            # Last observed state and the force asked for then (NaN: no period observed yet).
            obs[:, :4].copy(),
            np.full((n, 1), np.nan),
        )

    def _shortfall(self, s: FloatArray, s_prev: FloatArray, f_prev: FloatArray) -> FloatArray:
        """Estimated force the actuator did not give over the last period, N, (n,): 0 where it is not saturated.

        The one-period residual of the nominal model, ``s_k − A_d s_{k−1} − B_d F_{k−1}``, read along
        ``B_d`` (least squares); kept where it exceeds :attr:`saturation_threshold` and opposes the
        force asked for (a limit takes force away; it never adds any), zero elsewhere.
        """
        if self.saturation_threshold is None:
            return np.zeros(s.shape[0])
        asked = np.nan_to_num(f_prev[:, 0])
        residual = s - s_prev @ self._Ad.T - asked[:, None] * self._Bhd[None, :]
        missing = residual @ self._force_readout
        saturated = np.isfinite(f_prev[:, 0]) & (np.abs(missing) > self.saturation_threshold) & (missing * asked < 0.0)
        return np.asarray(np.where(saturated, missing, 0.0))

    def _project(self, value: FloatArray, center: FloatArray, size: FloatArray) -> FloatArray:
        """Per-gain projection onto ``|θ̂_i − θ̂_i(0)| ≤ projection_radius · max(|θ̂_i(0)|, 1)``."""
        radius = self.projection_radius * np.maximum(np.abs(size), 1.0)
        return np.asarray(np.clip(value, center - radius, center + radius))

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        if state is None:  # pragma: no cover - predict always passes a state for stateful agents
            raise RuntimeError("MRACAgent._control needs a state")
        s_m, kx, kr, w, s_prev, f_prev = state
        s, r = obs[:, :4], obs[:, 4:5]
        # Hedging with the estimated actuator output, one period late: the reference model is given the
        # force the plant did not get, and the laws do not adapt on a period the actuator was saturated.
        missing = self._shortfall(s, s_prev, f_prev)
        s_m = s_m + missing[:, None] * self._Bhd[None, :]
        adapt = (missing == 0.0).astype(np.float64)
        e = s - s_m
        ePB = e @ self._PB * adapt  # (n,)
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
        asked = np.clip(force, -self.force_limit, self.force_limit)[:, None]  # a known limit is hedged above
        return force / self.max_force, (s_m_next, kx, kr, w, s.copy(), asked)

    def as_statespace(self) -> Any:
        """The controller frozen at its initial gains: static, continuous, ``a = (−K s + K_1 r) / max_force``."""
        D = np.zeros((1, 6))
        D[0, :4] = self.kx0
        D[0, 4] = self.kr0
        return self._statespace(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((1, 0)), D / self.max_force, self.dt)
