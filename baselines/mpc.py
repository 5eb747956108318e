r"""Constrained linear MPC on the ZOH model: a long, move-blocked horizon around the LQR, solved by OSQP.

A reference governor in front of it keeps the target within the reach of the unconstrained plan.
"""

from __future__ import annotations

import math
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

__all__ = ["GOVERNOR_TILT", "MPCAgent"]

#: The heaviest rider the evaluator sweeps, kg: the governor's default tilt is set for it.
_HEAVIEST_RIDER = 160.0
#: Default tilt bound of the reference governor's plan, rad: half of ``θ_lim = atan(F_max / ((M + m) g))``
#: of a 160 kg rider with the default 500 N (Table 1 parameters).
GOVERNOR_TILT = 0.5 * math.atan(DEFAULT_MAX_FORCE / ((SegwayParams().M + _HEAVIEST_RIDER) * SegwayParams().g))

#: OSQP's status values accepted as a solution: ``solved`` (1) and ``solved inaccurate`` (2, counted apart).
_SOLVED, _SOLVED_INACCURATE = 1, 2
#: OSQP's initial ADMM step ``rho`` (its default); a cold-start retry resets the adapted value to it.
_RHO = 0.1


def _check_periods(name: str, value: object, example: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1 (control periods), got {value!r}; e.g. {name}={example}")
    return int(value)


class MPCAgent(ClassicalAgent):
    r"""Constrained linear MPC of the Segway on the nominal ZOH model (``Segway-v0``), Eq. 59 tracking.

    At every period, from the tracking error :math:`e_0 = [x - g,\ \dot x,\ \theta,\ \dot\theta]`
    to the target ``g`` (the reference ``r``, or the governed target where ``r`` is out of reach,
    below; held over the horizon), it plans ``N = horizon`` forces as the LQR's plus a correction,
    :math:`F_k = -K e_k + v_k`, and minimises

    .. math::

        \sum_{k=0}^{N-1} \big(e_k^T Q e_k + R F_k^2\big) + e_N^T P e_N + \rho \sum_{i} \epsilon_i^2
        \quad\text{s.t.}\quad e_{k+1} = A_d e_k + B_d F_k,\quad |F_{k_j}| \le F_{lim},\quad
        |\theta_{k_i} - \epsilon_i| \le \theta_{lim},

    with :math:`(A_d, B_d, Q, R)` and the gain ``K`` of :class:`LQRAgent`, and ``P`` the solution of
    the DARE (:func:`control.dare`). The force limit is hard, the tilt limit soft (a free slack
    ``ε_i`` per sample, weight ``ρ = tilt_penalty``), so the problem is always feasible (below).
    It applies ``F_0``.

    Move blocking
    -------------
    The correction is one free value ``v_0`` for the applied period, then one value per block of
    ``block`` periods (``v_k = w_j`` for every ``k`` of block ``j``): ``1 + ⌈(N − 1) / block⌉``
    unknowns instead of ``N``. Constraints are imposed at the first period of every block
    (``k_j``; the force, and the tilt from ``k_1 = 1`` on) and on the tilt at ``k = N``. Because
    each block's first force is :math:`-K e_{k_j} + w_j` and :math:`e_{k_j}` depends on earlier
    blocks only, every force row can be met in turn: the hard constraints are always feasible.
    The force between samples is the LQR's feedback around ``w_j`` and may leave the limit in the
    plan, never in the applied ``F_0`` (a sample itself).

    Why it equals the LQR when no constraint is active
    --------------------------------------------------
    Because ``P`` solves the DARE, the cost is exactly :math:`e_0^T P e_0 + h \sum_k v_k^2` with
    :math:`h = R + B_d^T P B_d` (completing the square step by step), i.e.
    :math:`e_0^T P e_0 + h \sum_j n_j w_j^2` with ``n_j`` the block lengths: a constant diagonal
    Hessian, no linear term, so the unconstrained optimum is ``w = 0``, the LQR, and only the
    constraint bounds depend on :math:`e_0`. A convex problem whose unconstrained optimum is
    feasible has it as its constrained optimum, so each period the predicted LQR trajectory
    :math:`e_k = (A_d - B_d K)^k e_0` is checked at the constraint samples for all rows at once
    (one matrix product); only rows where a constraint would be active go to OSQP. With no
    active constraint the action is the LQR's (tests/baselines/test_mpc.py checks it to 1e-12).

    Why 1.5 s, blocks of 0.1 s and a 0.2 rad tilt limit
    ---------------------------------------------------
    The LQR's dominant closed-loop poles are at −1.18 ± 0.77j rad/s (time constant 0.85 s). From
    a large tilt the force limit binds for the first half second and the rider's backswing (the
    LQR's fall backwards) peaks about a second after the start: the horizon must reach past that
    peak for the tilt constraint to brake before the backswing is built up. Blocks of 10 periods
    (0.1 s, an eighth of the time constant) keep the QP at 16 moves and 16 slacks. The limit sits
    below the tilts it must hold (the model is linear, the rider is not: at 0.4 rad ``cos θ`` is
    0.92), so that the plan brakes early enough for the nonlinear backswing, and further below the
    recovery limit of a heavy rider, whose backswing the nominal model underestimates (and more
    so behind a Kalman estimate, :class:`baselines.ObserverLQRAgent` with ``regulator="mpc"``). It was
    chosen on initial tilts of 0.25–0.42 rad at 100 kg and 0.8–0.9 ``θ_lim`` at 80–140 kg, with
    the full state and behind the filter (``docs/agents.md``, "MPC").

    Reference governor
    ------------------
    A far target makes a plan the nominal model cannot keep: from rest, a 2 m step asks the LQR
    for −452 N in its first period (backing off to tip the rider forward), the plan then leans
    the rider in proportion to the step, and a rider heavier than the model tilts further for
    the same force and can be stopped only below the smaller :math:`\theta_{lim}(m)` of
    :mod:`eval.plant_limits`. The terminal cost cannot help: the constraint that matters is
    violated by the model, not by the plan. So the MPC is given, instead of ``r``, the governed
    target (Gilbert & Kolmanovsky, "Nonlinear tracking control in the presence of state and
    control constraints: a generalized reference governor", Automatica 2002; Bemporad, "Reference
    governor for constrained nonlinear systems", IEEE TAC 1998)

    .. math::

        g_k = g_{k-1} + \kappa_k (r_k - g_{k-1}), \qquad \kappa_k \in [0, 1]\ \text{largest such that}

    the unconstrained (LQR) plan from the current state to ``g_k`` keeps ``|F| ≤ F_lim`` and
    ``|θ| ≤ governor_tilt`` at the MPC's constraint samples (the block starts, and ``N`` for the
    tilt). The plan is linear in ``κ``, so ``κ_k`` is a minimum over closed-form bounds (no QP). A constraint that the
    current state already breaks (a push, a large tilt) may not be made worse by moving the target,
    and only forbids that (``κ = 0`` holds the target where it is). ``g`` starts at the measured
    position at an episode start. Where ``κ_k = 1`` the target is ``r`` itself, so with no active
    constraint the MPC is still exactly the LQR; for ``r = 0`` (or any constant ``r`` once reached)
    the governor has nothing to do. The default ``governor_tilt`` is half the recovery limit
    :math:`\theta_{lim}` of a 160 kg rider (0.292 rad with 500 N), the heaviest rider the evaluator
    sweeps: the nominal plan leans the rider where even that rider could still be stopped; it was
    checked on steps of 1.6–4 m at 40–160 kg from rest (``docs/agents.md``, "MPC"). ``governor_tilt=None`` turns
    the governor off.

    Solver
    ------
    OSQP (Stellato et al., "OSQP: an operator splitting solver for quadratic programs",
    Math. Prog. Comp. 2020) on the condensed problem (unknowns ``[w, ε]``), set up once; per row
    only the bounds change. Each row is warm started (primal and dual) from its own previous
    solution, shifted by one period (kept in ``state``). A warm-started solve whose status is
    neither "solved" nor "solved inaccurate" is retried once from a cold start (primal and dual
    zero, the step ``rho`` back at its initial value; counted in :attr:`retries`); if that fails too, the row falls back to the LQR force
    clipped to ``F_lim``, and every fallback is counted in :attr:`fallbacks` (and
    :attr:`inaccurate` counts the inaccurate solutions used). Every OSQP call is timed
    (``time.perf_counter``, setup excluded) into :attr:`solve_times`, a retry as its own call;
    :attr:`qp_rows` and :attr:`rows` count rows solved by QP and rows seen.

    Memory (``state``)
    ------------------
    ``(x, y, g)``: per row the last QP's primal ``[w, ε]`` (forces in units of ``max_force``, slacks
    in rad) and dual, shifted by one period, zero at an episode start; and the governed target
    ``g`` (m), the cart position at an episode start (:meth:`initial_memory`).

    Linear view
    -----------
    :meth:`as_statespace` is the unconstrained equivalent, the LQR of Eq. 59 (``a = (−K s + K_1 r)
    / max_force``, discrete at ``dt``), which is what the controller is wherever no constraint is
    active (a governed target equals ``r`` there).

    The 175 N of the ``saturation`` scenario is not told to any agent: there the MPC plans against
    the env's 500 N unless built with ``force_limit=175.0``.

    Parameters
    ----------
    params, max_force, dt, weights
        As :class:`LQRAgent` (the same ``K``, ``Q``, ``R``); the nominal model.
    horizon : int
        Prediction horizon, control periods (default 150, 1.5 s).
    block : int
        Periods per move block after the first period (default 10).
    force_limit : float, optional
        Hard limit on ``|F|``, N (default ``max_force``, the env's actuator).
    tilt_limit : float
        Soft limit on ``|θ|`` at the samples, rad (default 0.2; the env's fall angle is 0.6).
    tilt_penalty : float
        Weight ``ρ`` of a slack, cost units per rad² per sample (default 1e4; the env's tilt weight
        is 1 per rad² per period).
    governor_tilt : float or None
        Tilt bound of the reference governor's plan, rad (default 0.146, half of ``θ_lim`` at
        160 kg); ``None``: no governor, the MPC is given ``r``.
    max_iter : int
        OSQP's iteration limit per solve (default 20 000).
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
        horizon: int = 150,
        block: int = 10,
        force_limit: float | None = None,
        tilt_limit: float = 0.2,
        tilt_penalty: float = 1e4,
        governor_tilt: float | None = GOVERNOR_TILT,
        max_iter: int = 20_000,
    ) -> None:
        super().__init__(max_force=max_force, dt=dt)
        try:
            import osqp
        except ImportError as exc:  # pragma: no cover - osqp is a dependency of the package
            raise ImportError(f'MPCAgent needs the OSQP solver: pip install "osqp>=1.0,<2" ({exc})') from exc
        self.lqr = LQRAgent(params=params, max_force=max_force, dt=dt, weights=weights)
        self.params = self.lqr.params
        self.K, self.Ad, self.Bd, self.Q, self.R = self.lqr.K, self.lqr.Ad, self.lqr.Bd, self.lqr.Q, self.lqr.R
        self.horizon = _check_periods("horizon", horizon, 150)
        self.block = _check_periods("block", block, 10)
        self.force_limit = check_force_limit(force_limit, self.max_force)
        self.tilt_limit = check_positive("tilt_limit", tilt_limit, "rad")
        self.tilt_penalty = check_positive("tilt_penalty", tilt_penalty, "(cost per rad²)")
        self.governor_tilt = None if governor_tilt is None else check_positive("governor_tilt", governor_tilt, "rad")
        max_iter = _check_periods("max_iter", max_iter, 20_000)
        P, _, _ = control.dare(self.Ad, self.Bd, self.Q, self.R)
        #: Terminal weight, the DARE solution, shape (4, 4).
        self.P: FloatArray = np.asarray(P)
        #: Closed-loop poles of the unconstrained controller (the LQR's), z-plane.
        self.poles: FloatArray = self.lqr.poles
        self._build_prediction()
        n_w, n_s = len(self.block_starts), len(self.tilt_samples)
        self._solver = osqp.OSQP()
        self._solver.setup(
            P=self._hessian,
            q=np.zeros(n_w + n_s),
            A=self._constraints,
            l=-np.ones(n_w + n_s),
            u=np.ones(n_w + n_s),
            eps_abs=1e-4,  # polishing then gives the active-set solution
            eps_rel=1e-4,
            rho=_RHO,
            max_iter=max_iter,
            polishing=True,
            verbose=False,
            warm_starting=True,
        )
        #: Seconds of every OSQP solve since construction (or :meth:`reset_stats`).
        self.solve_times: list[float] = []
        self.fallbacks = 0
        self.retries = 0
        self.inaccurate = 0
        self.qp_rows = 0
        self.rows = 0

    def _build_prediction(self) -> None:
        """Free response (``w = 0``) and response to each move ``w_j`` of the sampled forces and tilts."""
        N, F, M = self.horizon, self.max_force, self.block
        #: First period of every move block, ``k_j`` (``k_0 = 0``, then ``1, 1 + block, …``).
        self.block_starts: tuple[int, ...] = (0, *range(1, N, M))
        #: Periods whose predicted tilt is constrained: the block starts from 1 on, and ``N``.
        self.tilt_samples: tuple[int, ...] = (*self.block_starts[1:], N)
        n_w = len(self.block_starts)
        block_of = np.searchsorted(np.asarray(self.block_starts), np.arange(N), side="right") - 1
        Acl = self.Ad - self.Bd @ self.K
        # Simulate the free response and the response to a unit move (in units of max_force) per block.
        free = np.zeros((N + 1, 4, 4))
        free[0] = np.eye(4)
        force_free = np.zeros((N, 4))
        force_move = np.zeros((N, n_w))
        resp = np.zeros((N + 1, 4, n_w))
        for k in range(N):
            move = np.zeros(n_w)
            move[block_of[k]] = F
            force_free[k] = -(self.K @ free[k])[0]
            force_move[k] = -(self.K @ resp[k])[0] + move
            free[k + 1] = Acl @ free[k]
            resp[k + 1] = Acl @ resp[k] + self.Bd @ move[None, :]
        ks, ts = list(self.block_starts), list(self.tilt_samples)
        # Rows: a = F / max_force at the block starts; tilt at the samples, rad.
        self._free_force = force_free[ks] / F  # (n_w, 4)
        self._free_tilt = free[ts, 2, :]  # (n_s, 4)
        move_force = force_move[ks] / F  # (n_w, n_w), lower triangular with unit diagonal
        move_tilt = resp[ts, 2, :]  # (n_s, n_w)
        n_s = len(ts)
        self._constraints = sparse.csc_matrix(np.block([[move_force, np.zeros((n_w, n_s))], [move_tilt, -np.eye(n_s)]]))
        h = float((self.R + self.Bd.T @ self.P @ self.Bd)[0, 0]) * F * F
        lengths = np.bincount(block_of, minlength=n_w).astype(np.float64)
        self._hessian = sparse.diags(np.r_[2.0 * h * lengths, np.full(n_s, 2.0 * self.tilt_penalty)], format="csc")
        # Warm-start shift: the move (sample) of now+k is the previous plan's at k + 1.
        self._shift_w = block_of[np.minimum(np.asarray(ks) + 1, N - 1)]
        self._shift_s = np.minimum(np.searchsorted(np.asarray(ts), np.asarray(ts) + 1), n_s - 1)

    def reset_stats(self) -> None:
        """Forget the timing and counters."""
        self.solve_times.clear()
        self.fallbacks = self.retries = self.inaccurate = self.qp_rows = self.rows = 0

    def initial_memory(self, position: FloatArray) -> State:
        """Fresh memory for rows whose cart is at ``position`` (n,), m: no plan yet, the target held there."""
        n = len(self.block_starts) + len(self.tilt_samples)
        rows = position.shape[0]
        return (np.zeros((rows, n)), np.zeros((rows, n)), np.asarray(position, dtype=np.float64).copy())

    def _initial_state(self, obs: FloatArray) -> State | None:
        return self.initial_memory(obs[:, 0])

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        if state is None:  # pragma: no cover - predict always passes a state for stateful agents
            raise RuntimeError("MPCAgent._control needs a state")
        return self.plan(obs[:, :4], obs[:, 4], np.zeros(obs.shape[0]), state)

    def _governed_target(self, e: FloatArray, r: FloatArray, target: FloatArray, tilt: float) -> FloatArray:
        """The governor's new target (n,), m, from the error ``e`` (n, 4) to the previous ``target`` (n,).

        ``e`` is ``[x − target, ẋ − ṙ, θ, θ̇]``, ``r`` (n,) the reference, m, ``tilt`` the plan's tilt
        bound, rad. Returns ``r`` itself in the rows where the whole step to it is admissible.
        """
        step = r - target
        moving = np.flatnonzero(step != 0.0)  # elsewhere the target is r already
        governed = r.copy()
        if moving.size == 0:
            return governed
        kappa = np.ones(moving.size)
        f_lim = self.force_limit / self.max_force
        for rows, limit in ((self._free_force, f_lim), (self._free_tilt, tilt)):
            now = e[moving] @ rows.T  # the plan towards the held target, at the constraint samples
            slope = -step[moving, None] * rows[:, 0]  # its change per unit of kappa (e_x moves by -kappa * step)
            bound = np.maximum(limit, np.abs(now))  # a broken constraint may not get worse
            room = bound - np.sign(slope) * now
            allowed = np.divide(room, np.abs(slope), out=np.full_like(now, np.inf), where=slope != 0.0)
            kappa = np.minimum(kappa, allowed.min(axis=1))
        kappa = np.clip(kappa, 0.0, 1.0)
        governed[moving] = np.where(kappa >= 1.0, r[moving], target[moving] + kappa * step[moving])
        return governed

    def plan(self, s: FloatArray, r: FloatArray, r_dot: FloatArray, memory: State) -> tuple[FloatArray, State]:
        """The normalised force (n,) for states ``s`` (n, 4), references ``r`` (n,) m, ``ṙ`` (n,) m/s fed forward.

        The MPC acts on the error ``[x − g, ẋ − ṙ, θ, θ̇]`` to the governed target ``g``;
        :class:`MPCAgent` itself passes ``ṙ = 0`` (Eq. 59, as :class:`LQRAgent`), an observer with
        the feed-forward its ``ṙ``. ``memory`` is :meth:`initial_memory`'s layout; returns the next.
        """
        e0 = s.copy()
        e0[:, 1] -= r_dot
        target = r
        if self.governor_tilt is not None:
            held = e0.copy()
            held[:, 0] -= memory[2]
            target = self._governed_target(held, r, memory[2], self.governor_tilt)
        e0[:, 0] -= target
        free_force = e0 @ self._free_force.T  # (n, n_w), units of max_force
        free_tilt = e0 @ self._free_tilt.T  # (n, n_s), rad
        f_lim = self.force_limit / self.max_force
        active = (np.abs(free_force) > f_lim).any(axis=1) | (np.abs(free_tilt) > self.tilt_limit).any(axis=1)
        action = free_force[:, 0].copy()
        x_next, y_next = np.zeros_like(memory[0]), np.zeros_like(memory[1])
        self.rows += s.shape[0]
        n_w = len(self.block_starts)
        for i in np.flatnonzero(active):
            solved = self._solve(free_force[i], free_tilt[i], f_lim, memory[0][i], memory[1][i])
            if solved is None:
                self.fallbacks += 1
                action[i] = np.clip(free_force[i, 0], -f_lim, f_lim)
                continue
            x, y = solved
            # The solver's tolerance must not break the hard limit.
            action[i] = np.clip(free_force[i, 0] + x[0], -f_lim, f_lim)
            shift = np.r_[self._shift_w, n_w + self._shift_s]
            x_next[i], y_next[i] = x[shift], y[shift]
        self.qp_rows += int(active.sum())
        return action, (x_next, y_next, np.asarray(target, dtype=np.float64).copy())

    def _solve(
        self, free_force: FloatArray, free_tilt: FloatArray, f_lim: float, x: FloatArray, y: FloatArray
    ) -> tuple[FloatArray, FloatArray] | None:
        lower = np.r_[-f_lim - free_force, -self.tilt_limit - free_tilt]
        upper = np.r_[f_lim - free_force, self.tilt_limit - free_tilt]
        self._solver.update(l=lower, u=upper)
        result = self._timed_solve(x, y)
        status = result.info.status_val
        if status not in (_SOLVED, _SOLVED_INACCURATE):
            self.retries += 1
            self._solver.update_settings(rho=_RHO)
            result = self._timed_solve(np.zeros_like(x), np.zeros_like(y))
            status = result.info.status_val
        if status not in (_SOLVED, _SOLVED_INACCURATE):
            return None
        self.inaccurate += status == _SOLVED_INACCURATE
        return np.asarray(result.x, dtype=np.float64), np.asarray(result.y, dtype=np.float64)

    def _timed_solve(self, x: FloatArray, y: FloatArray) -> Any:
        self._solver.warm_start(x=x, y=y)
        start = time.perf_counter()
        result = self._solver.solve(raise_error=False)
        self.solve_times.append(time.perf_counter() - start)
        return result

    def as_statespace(self) -> Any:
        """The unconstrained equivalent (the LQR of Eq. 59), static and discrete at ``dt``."""
        return self._statespace(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((1, 0)), self.lqr._gain, self.dt)
