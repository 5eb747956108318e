r"""The classical cascade: a PID angle loop inside a PD position loop (the baseline the paper says falls short)."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from baselines._common import (
    DEFAULT_MAX_FORCE,
    STATE_OBS_NAMES,
    ClassicalAgent,
    FloatArray,
    State,
    check_nonnegative,
    check_params,
    check_positive,
    design_model,
    require_stable,
)
from segway_env import DT, SegwayParams

__all__ = ["PIDAgent"]


class PIDAgent(ClassicalAgent):
    r"""Cascade PID on ``Segway-v0``: the position loop commands a lean, the angle loop holds it.

    .. math::

        \theta_{ref} = \mathrm{sat}_{\theta_{max}}\big(k_{p,x}(r - x) + k_{d,x}(\dot r - \dot x_f)
            + k_{i,x} z_x\big),

        F = k_{p,\theta}(\theta - \theta_{ref}) + k_{d,\theta}\,\dot\theta_f + k_{i,\theta} z_\theta .

    To move forward the rider must lean forward (a steady lean ``θ`` gives ``ẍ ≈ g θ``), and to
    lean forward the cart must first back off (a forward force tilts the rider back), which is why
    the outer loop's output is a *lean* and why the loop is non-minimum phase: the transfer from
    ``θ`` to ``x`` has zeros at :math:`\pm\sqrt{g\,m l / (I + m l^2)} = \pm 2.39` rad/s (Table 1), which
    caps the position bandwidth well below that.

    What a practitioner adds to the textbook loops
    ----------------------------------------------
    - **Filtered derivative** on the measurement: the D terms act on the measured rates ``ẋ``,
      ``θ̇`` (no derivative kick on reference steps) through a first-order low-pass of time
      constant ``derivative_filter`` s, :math:`y_{f,k} = y_{f,k-1} + \alpha (y_k - y_{f,k-1})`,
      :math:`\alpha = 1 - e^{-dt/T_f}` (``T_f = 0``: the raw rate). It starts at 0.
    - **Lean limit**: the commanded lean is saturated at ``±max_lean`` rad (a setpoint limit), so a
      large reference step asks for a bounded lean, and with it a bounded force, instead of
      saturating the actuator; the position integrator stops while the lean limit holds
      (conditional integration).
    - **Anti-windup by back-calculation** (Åström & Hägglund, *Advanced PID Control*, 2006, §3.5)
      on the angle integrator: :math:`z_{\theta,k+1} = z_{\theta,k} + dt\,\big(e_k + (F^{sat}_k -
      F_k) / (k_{i,\theta} T_t)\big)` with :math:`F^{sat}` the force clipped to the actuator range
      ``±max_force`` the agent knows, and ``T_t = tracking_time`` s. A lower limit it is not told
      (the 175 N of ``saturation``) is not seen; the lean limit keeps a 1 m step's force below it.

    The integrators are advanced by forward Euler. In the linear regime (no limit active) the agent
    *is* the discrete state space :meth:`as_statespace` returns (states ``z_theta``, ``z_x`` where
    their gains are non-zero, and the filtered rates ``x_dot_f``, ``theta_dot_f`` where
    ``derivative_filter > 0``).

    Tuning (defaults)
    -----------------
    Chosen by sequential loop closure (angle loop first, then the position loop around it) and a
    coarse grid on the training seeds of the default scenarios (``SEED_BASE + 1 000 000 + i``), not
    by an optimiser; the README gives the grid and the scores. A PD–PD cascade is a (structured)
    state feedback, so it could in principle copy the LQR's gain; the classical structure with an
    angle integrator gives slower poles than the LQR's.

    Parameters
    ----------
    params, max_force, dt
        Nominal model (used only to check stability), force scale and actuator range (N), control period (s).
    kp_theta, ki_theta, kd_theta : float
        Angle-loop gains, N/rad, N/(rad·s), N·s/rad.
    kp_x, ki_x, kd_x : float
        Position-loop gains, rad/m, rad/(m·s), rad·s/m.
    derivative_filter : float
        Time constant of the low-pass on the measured rates, s (0: none).
    max_lean : float
        Limit of the commanded lean ``|θ_ref|``, rad.
    tracking_time : float
        Back-calculation time constant ``T_t`` of the angle integrator, s.
    """

    env_id: ClassVar[str] = "Segway-v0"
    name: ClassVar[str] = "PID"
    obs_names: ClassVar[tuple[str, ...]] = STATE_OBS_NAMES

    def __init__(
        self,
        *,
        params: SegwayParams | None = None,
        max_force: float = DEFAULT_MAX_FORCE,
        dt: float = DT,
        kp_theta: float = 3000.0,
        ki_theta: float = 1000.0,
        kd_theta: float = 800.0,
        kp_x: float = 0.06,
        ki_x: float = 0.0,
        kd_x: float = 0.1,
        derivative_filter: float = 0.01,
        max_lean: float = 0.12,
        tracking_time: float = 0.3,
    ) -> None:
        super().__init__(max_force=max_force, dt=dt)
        self.params = check_params(params)
        self.kp_theta = check_positive("kp_theta", kp_theta, "N/rad")
        self.ki_theta = check_nonnegative("ki_theta", ki_theta, "N/(rad·s)")
        self.kd_theta = check_nonnegative("kd_theta", kd_theta, "N·s/rad")
        self.kp_x = check_nonnegative("kp_x", kp_x, "rad/m")
        self.ki_x = check_nonnegative("ki_x", ki_x, "rad/(m·s)")
        self.kd_x = check_nonnegative("kd_x", kd_x, "rad·s/m")
        self.derivative_filter = check_nonnegative("derivative_filter", derivative_filter, "s")
        self.max_lean = check_positive("max_lean", max_lean, "rad")
        self.tracking_time = check_positive("tracking_time", tracking_time, "s")
        #: Weight of the new rate sample in the filtered rate (1: no filter).
        self.alpha = 1.0 - math.exp(-self.dt / self.derivative_filter) if self.derivative_filter else 1.0
        states = (
            (["z_theta"] if self.ki_theta else [])
            + (["z_x"] if self.ki_x else [])
            + (["x_dot_f", "theta_dot_f"] if self.derivative_filter else [])
        )
        self.state_names = tuple(states)
        self._build_linear()

        # Nominal closed loop: plant (Ad, Bd·F_max) with the observation [s, r, ṙ] at r = ṙ = 0.
        _, _, Ad, Bd = design_model(self.params, self.dt)
        Bp = Bd * self.max_force
        top = np.hstack([Ad + Bp @ self._Dd[:, :4], Bp @ self._Cd])
        bottom = np.hstack([self._Bd[:, :4], self._Ad])
        #: Nominal closed-loop poles (z-plane), plant then controller states.
        self.poles: FloatArray = np.linalg.eigvals(np.vstack([top, bottom]))
        require_stable("PIDAgent", self.poles, discrete=True)

    def _build_linear(self) -> None:
        """The unsaturated controller as a discrete state space ``q⁺ = A q + B o``, ``a = C q + D o``."""
        names, nq, a = self.state_names, len(self.state_names), self.alpha
        # Filtered rates as maps of (q, o): y_f = (1 − α) q_f + α y.
        rate_q, rate_o = np.zeros((2, nq)), np.zeros((2, 6))
        for row, (state, obs_index) in enumerate((("x_dot_f", 1), ("theta_dot_f", 3))):
            if state in names:
                rate_q[row, names.index(state)] = 1.0 - a
            rate_o[row, obs_index] = a
        # θ_ref = kp_x (r − x) + kd_x (ṙ − ẋ_f) + ki_x z_x, then e = θ − θ_ref and F.
        ref_q = -self.kd_x * rate_q[0]
        ref_o = self.kp_x * np.array([-1.0, 0.0, 0.0, 0.0, 1.0, 0.0]) - self.kd_x * rate_o[0]
        ref_o[5] += self.kd_x
        if "z_x" in names:
            ref_q[names.index("z_x")] += self.ki_x
        e_q, e_o = -ref_q, np.eye(6)[2] - ref_o
        force_q = self.kp_theta * e_q + self.kd_theta * rate_q[1]
        force_o = self.kp_theta * e_o + self.kd_theta * rate_o[1]
        if "z_theta" in names:
            force_q[names.index("z_theta")] += self.ki_theta
        A, B = np.eye(nq), np.zeros((nq, 6))
        for i, state in enumerate(names):
            if state == "z_theta":
                A[i] += self.dt * e_q
                B[i] = self.dt * e_o
            elif state == "z_x":
                B[i] = self.dt * np.array([-1.0, 0.0, 0.0, 0.0, 1.0, 0.0])
            else:
                A[i], B[i] = rate_q[0 if state == "x_dot_f" else 1], rate_o[0 if state == "x_dot_f" else 1]
        self._Ad, self._Bd = A, B
        self._Cd, self._Dd = force_q[None, :] / self.max_force, force_o[None, :] / self.max_force
        self._rate_q, self._rate_o = rate_q, rate_o

    def _initial_state(self, obs: FloatArray) -> State | None:
        return (np.zeros((obs.shape[0], len(self.state_names))),)

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        if state is None:  # pragma: no cover - predict always passes a state for stateful agents
            raise RuntimeError("PIDAgent._control needs a state")
        q = state[0]
        names = self.state_names
        x, theta, r, r_dot = obs[:, 0], obs[:, 2], obs[:, 4], obs[:, 5]
        rates = q @ self._rate_q.T + obs @ self._rate_o.T  # filtered ẋ, θ̇, (n, 2)
        z_x = q[:, names.index("z_x")] if "z_x" in names else np.zeros(len(obs))
        lean = self.kp_x * (r - x) + self.kd_x * (r_dot - rates[:, 0]) + self.ki_x * z_x
        theta_ref = np.clip(lean, -self.max_lean, self.max_lean)
        e = theta - theta_ref
        z_theta = q[:, names.index("z_theta")] if "z_theta" in names else np.zeros(len(obs))
        force = self.kp_theta * e + self.kd_theta * rates[:, 1] + self.ki_theta * z_theta
        q_next = q.copy()
        if "z_theta" in names:
            windup = (np.clip(force, -self.max_force, self.max_force) - force) / (self.ki_theta * self.tracking_time)
            q_next[:, names.index("z_theta")] = z_theta + self.dt * (e + windup)
        if "z_x" in names:  # conditional integration: not while the lean limit holds
            q_next[:, names.index("z_x")] = z_x + self.dt * (r - x) * (lean == theta_ref)
        if self.derivative_filter:
            q_next[:, names.index("x_dot_f")] = rates[:, 0]
            q_next[:, names.index("theta_dot_f")] = rates[:, 1]
        return force / self.max_force, (q_next,)

    def as_statespace(self) -> Any:
        """The unsaturated discrete controller at ``dt``: states :attr:`state_names`, output ``a``."""
        return self._statespace(self._Ad, self._Bd, self._Cd, self._Dd, self.dt)
