r"""Constrained linear MPC on the ZOH model, solved by OSQP where a constraint is active."""

from __future__ import annotations

import time
from typing import Any, ClassVar

import control
import numpy as np
from scipy import sparse

from baselines._common import (
    DEFAULT_MAX_FORCE,
    STATE_OBS_NAMES,
    ClassicalAgent,
    FloatArray,
    State,
    check_force_limit,
    check_positive,
)
from baselines.lqr import LQRAgent
from segway_env import DT, CostWeights, SegwayParams

__all__ = ["MPCAgent"]


def _check_horizon(horizon: object) -> int:
    if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 1:
        raise ValueError(f"horizon must be an integer >= 1 (control periods), got {horizon!r}; e.g. horizon=50")
    return int(horizon)


class MPCAgent(ClassicalAgent):
    r"""Constrained linear MPC of the Segway on the nominal ZOH model (``Segway-v0``), Eq. 59 tracking.

    At every period, from the tracking error :math:`e_0 = [x - r,\ \dot x,\ \theta,\ \dot\theta]`
    (``r`` held over the horizon), it minimises over ``N = horizon`` forces

    .. math::

        \sum_{k=0}^{N-1} \big(e_k^T Q e_k + R F_k^2\big) + e_N^T P e_N + \rho \sum_{k=1}^{N} \epsilon_k^2
        \quad\text{s.t.}\quad e_{k+1} = A_d e_k + B_d F_k,\quad |F_k| \le F_{lim},\quad
        |\theta_k - \epsilon_k| \le \theta_{lim},

    with :math:`(A_d, B_d, Q, R)` and the gain ``K`` of :class:`LQRAgent`, and ``P`` the solution of
    the DARE (:func:`control.dare`). The force limit is hard, the tilt limit soft (a free slack
    ``ε_k`` per step with weight ``ρ = tilt_penalty``), so the problem is always feasible. It applies ``F_0``.

    Why it equals the LQR when no constraint is active
    --------------------------------------------------
    Write :math:`F_k = -K e_k + v_k`. Because ``P`` solves the DARE, the cost is exactly
    :math:`e_0^T P e_0 + h \sum_k v_k^2` with :math:`h = R + B_d^T P B_d` (completing the square
    step by step), so the unconstrained optimum is ``v = 0``, i.e. the LQR, and the constrained
    problem is the projection of ``v = 0`` onto the constraints: a QP with a constant diagonal
    Hessian whose bounds alone depend on :math:`e_0`. A convex problem whose unconstrained
    optimum is feasible has it as its constrained optimum, so each period the predicted LQR
    trajectory :math:`e_k = (A_d - B_d K)^k e_0` is checked for all rows at once (one matrix
    product); only rows where a constraint would be active go to OSQP. With no active
    constraint the action is the LQR's (tests/baselines/test_mpc.py checks equality to 1e-12).

    Solver
    ------
    OSQP (Stellato et al., "OSQP: an operator splitting solver for quadratic programs",
    Math. Prog. Comp. 2020), set up once; per row only the bounds change, and each row is warm
    started from its own previous solution shifted by one period (kept in ``state``). A solve
    that does not reach "solved" falls back to the LQR force clipped to ``F_lim`` and is counted in
    :attr:`fallbacks`. Every OSQP call is timed (``time.perf_counter``, setup excluded) into
    :attr:`solve_times`; :attr:`qp_rows` and :attr:`rows` count rows solved by QP and rows seen.

    Memory (``state``)
    ------------------
    ``(z,)``: per row the last QP solution ``[e_1 … e_N, a_0 … a_{N-1}, ε_1 … ε_N]`` (predicted
    errors, forces in units of ``max_force``, tilt slacks in rad), shape ``(n, 6N)``, shifted by
    one period; zero at an episode start.

    Linear view
    -----------
    :meth:`as_statespace` is the unconstrained equivalent, the LQR of Eq. 59 (``a = (−K s + K_1 r)
    / max_force``, discrete at ``dt``), which is what the controller is wherever no constraint is
    active.

    Measured
    --------
    ``tilt`` scenario (hold ``r = 0`` from ±0.2, ±0.3, ±0.35 rad), version 2, on an idle machine
    (load average 0.3, 2 cores): 636 of 36 000 row-steps needed a QP (the ±500 N limit binds in
    the first periods from ±0.35 rad), 0.58 ms per solve on average (median 0.47, p95 1.10, max
    3.58 ms); no fall; the cost equals the LQR's to four digits. ``make bench``
    (:mod:`benchmarks.mpc`) repeats the measurement and writes it to ``BENCHMARKS.md``. The 175 N of the ``saturation``
    scenario is not told to any agent: there the MPC is the clipped LQR unless built with
    ``force_limit=175.0``. ``tilt_penalty`` 10⁴ instead of 100 made
    OSQP's iterations 5× as many.

    Parameters
    ----------
    params, max_force, dt, weights
        As :class:`LQRAgent` (the same ``K``, ``Q``, ``R``).
    horizon : int
        Prediction horizon, control periods (default 50, 0.5 s).
    force_limit : float, optional
        Hard limit on ``|F|``, N (default ``max_force``, the env's actuator).
    tilt_limit : float
        Soft limit on ``|θ_k|``, k = 1…N, rad (default 0.4; the env's fall angle is 0.6).
    tilt_penalty : float
        Weight ``ρ`` of the tilt slack, cost units per rad² per step (default 100; the env's tilt
        weight is 1).
    """

    env_id: ClassVar[str] = "Segway-v0"
    name: ClassVar[str] = "MPC"
    obs_names: ClassVar[tuple[str, ...]] = STATE_OBS_NAMES

    def __init__(
        self,
        *,
        params: SegwayParams | None = None,
        max_force: float = DEFAULT_MAX_FORCE,
        dt: float = DT,
        weights: CostWeights | None = None,
        horizon: int = 50,
        force_limit: float | None = None,
        tilt_limit: float = 0.4,
        tilt_penalty: float = 100.0,
    ) -> None:
        super().__init__(max_force=max_force, dt=dt)
        try:
            import osqp
        except ImportError as exc:  # pragma: no cover - osqp is a dependency of the package
            raise ImportError(f'MPCAgent needs the OSQP solver: pip install "osqp>=1.0,<2" ({exc})') from exc
        self.lqr = LQRAgent(params=params, max_force=max_force, dt=dt, weights=weights)
        self.params = self.lqr.params
        self.K, self.Ad, self.Bd, self.Q, self.R = self.lqr.K, self.lqr.Ad, self.lqr.Bd, self.lqr.Q, self.lqr.R
        self.horizon = _check_horizon(horizon)
        self.force_limit = check_force_limit(force_limit, self.max_force)
        self.tilt_limit = check_positive("tilt_limit", tilt_limit, "rad")
        self.tilt_penalty = check_positive("tilt_penalty", tilt_penalty, "(cost per rad²)")
        P, _, _ = control.dare(self.Ad, self.Bd, self.Q, self.R)
        #: Terminal weight, the DARE solution, shape (4, 4).
        self.P: FloatArray = np.asarray(P)
        #: Closed-loop poles of the unconstrained controller (the LQR's), z-plane.
        self.poles: FloatArray = self.lqr.poles
        self._build_prediction()
        self._solver = osqp.OSQP()
        self._solver.setup(
            P=self._hessian,
            q=self._linear,
            A=self._constraints,
            l=-np.ones(self._constraints.shape[0]),
            u=np.ones(self._constraints.shape[0]),
            eps_abs=1e-3,  # polishing then gives the active-set solution to machine precision
            eps_rel=1e-3,
            max_iter=4000,
            polishing=True,
            verbose=False,
            warm_starting=True,
        )
        #: Seconds of every OSQP solve since construction (or :meth:`reset_stats`).
        self.solve_times: list[float] = []
        self.fallbacks = 0
        self.qp_rows = 0
        self.rows = 0

    def _build_prediction(self) -> None:
        """Free response (``v = 0``) and response to ``v`` of the predicted forces and tilts."""
        N, F = self.horizon, self.max_force
        Acl = self.Ad - self.Bd @ self.K
        powers = [np.eye(4)]
        for _ in range(N):
            powers.append(Acl @ powers[-1])
        # Free response: F_k = -K Acl^k e0 (k < N), theta_k = c Acl^k e0 (1 <= k <= N), in units of F / rad.
        self._free_force = np.vstack([-(self.K @ powers[k]) for k in range(N)]) / F  # (N, 4), units of max_force
        self._free_tilt = np.vstack([powers[k][2:3] for k in range(1, N + 1)])  # (N, 4)
        # Sparse QP (states kept as variables, OSQP's MPC form), z = [e_1..e_N, a_0..a_{N-1}, s_1..s_N]
        # with a_k = F_k / max_force: dynamics as equality rows whose bounds carry Ad e_0, one box row
        # per force, and theta_k - s_k in [-lim, lim] with the slack s_k free and weighted by rho s_k².
        nx = 4 * N
        Bs = self.Bd * F
        dyn = sparse.lil_matrix((nx, nx + 2 * N))
        for k in range(N):
            dyn[4 * k : 4 * k + 4, 4 * k : 4 * k + 4] = -np.eye(4)
            if k:
                dyn[4 * k : 4 * k + 4, 4 * (k - 1) : 4 * k] = self.Ad
            dyn[4 * k : 4 * k + 4, nx + k] = Bs
        force = sparse.hstack([sparse.csc_matrix((N, nx)), sparse.eye(N), sparse.csc_matrix((N, N))])
        pick = sparse.lil_matrix((N, nx))
        for k in range(N):
            pick[k, 4 * k + 2] = 1.0
        tilt = sparse.hstack([pick, sparse.csc_matrix((N, N)), -sparse.eye(N)])
        self._constraints = sparse.csc_matrix(sparse.vstack([dyn, force, tilt]))
        R_a = float(self.R[0, 0]) * F * F
        blocks = [self.Q] * (N - 1) + [self.P]
        self._hessian = sparse.csc_matrix(
            2.0 * sparse.block_diag([sparse.block_diag(blocks), sparse.eye(N) * R_a, sparse.eye(N) * self.tilt_penalty])
        )
        #: Linear cost term of e_0 (e_0ᵀ Q e_0 is constant), zero.
        self._linear = np.zeros(nx + 2 * N)

    def reset_stats(self) -> None:
        """Forget the timing and counters."""
        self.solve_times.clear()
        self.fallbacks = self.qp_rows = self.rows = 0

    def _initial_state(self, obs: FloatArray) -> State | None:
        return (np.zeros((obs.shape[0], 6 * self.horizon)),)

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        if state is None:  # pragma: no cover - predict always passes a state for stateful agents
            raise RuntimeError("MPCAgent._control needs a state")
        e0 = obs[:, :4].copy()
        e0[:, 0] -= obs[:, 4]
        free_force = e0 @ self._free_force.T  # (n, N), units of max_force
        free_tilt = e0 @ self._free_tilt.T  # (n, N), rad
        f_lim = self.force_limit / self.max_force
        active = (np.abs(free_force) > f_lim).any(axis=1) | (np.abs(free_tilt) > self.tilt_limit).any(axis=1)
        action = free_force[:, 0].copy()
        z_next = np.zeros_like(state[0])
        self.rows += obs.shape[0]
        for i in np.flatnonzero(active):
            z = self._solve(e0[i], f_lim, state[0][i])
            if z is None:
                self.fallbacks += 1
                action[i] = np.clip(free_force[i, 0], -f_lim, f_lim)
                continue
            N = 4 * self.horizon
            action[i] = np.clip(z[N], -f_lim, f_lim)  # the solver's tolerance must not break the hard limit
            # Shift the plan by one period for the next warm start (the last step repeats).
            for lo, hi, width in ((0, N, 4), (N, N + self.horizon, 1), (N + self.horizon, len(z), 1)):
                z_next[i, lo : hi - width] = z[lo + width : hi]
                z_next[i, hi - width : hi] = z[hi - width : hi]
        self.qp_rows += int(active.sum())
        return action, (z_next,)

    def _solve(self, e0: FloatArray, f_lim: float, warm: FloatArray) -> Any:
        N = self.horizon
        first = np.zeros(4 * N)
        first[:4] = -(self.Ad @ e0)
        lower = np.r_[first, np.full(N, -f_lim), np.full(N, -self.tilt_limit)]
        upper = np.r_[first, np.full(N, f_lim), np.full(N, self.tilt_limit)]
        self._solver.update(l=lower, u=upper)
        self._solver.warm_start(x=warm)
        start = time.perf_counter()
        result = self._solver.solve(raise_error=False)
        self.solve_times.append(time.perf_counter() - start)
        if result.info.status_val not in (1, 2):  # OSQP_SOLVED, OSQP_SOLVED_INACCURATE
            return None
        return np.asarray(result.x, dtype=np.float64)

    def as_statespace(self) -> Any:
        """The unconstrained equivalent (the LQR of Eq. 59), static and discrete at ``dt``."""
        return self._statespace(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((1, 0)), self.lqr._gain, self.dt)
