r"""The classical cascade: a PID angle loop inside a PD position loop (the baseline the paper says falls short)."""

from __future__ import annotations

from typing import Any, ClassVar

import control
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

        \theta_{ref} = k_{p,x}(r - x) + k_{d,x}(\dot r - \dot x) + k_{i,x}\!\int (r - x)\,dt,

        F = k_{p,\theta}(\theta - \theta_{ref}) + k_{d,\theta}\,\dot\theta
            + k_{i,\theta}\!\int(\theta - \theta_{ref})\,dt .

    To move forward the rider must lean forward (a steady lean ``θ`` gives ``ẍ ≈ g θ``), and to
    lean forward the cart must first back off (a forward force tilts the rider back), which is why
    the outer loop's output is a *lean* and why the loop is non-minimum phase: the transfer from
    ``θ`` to ``x`` has zeros at :math:`\pm\sqrt{g\,m l / (I + m l^2)} = \pm 2.39` rad/s (Table 1), which
    caps the position bandwidth well below that.

    The derivative terms use the measured rates ``ẋ``, ``θ̇`` (no numerical differentiation and no
    derivative kick on reference steps). The integrators are advanced by forward Euler (the exact
    ZOH discretisation of an integrator fed a sampled signal); the agent *is* the discrete state
    space :meth:`as_statespace` returns. No anti-windup: with a saturating ``force_limit`` the angle
    integrator winds up.

    Tuning (defaults)
    -----------------
    Chosen by classical sequential loop closure and a coarse grid on the nominal poles, not by an
    optimiser: ``kp_theta = 3000`` N/rad, ``kd_theta = 700`` N·s/rad, ``ki_theta = 1000``
    N/(rad·s), ``kp_x = 0.06`` rad/m, ``kd_x = 0.1`` rad·s/m, ``ki_x = 0``. A PD–PD cascade is a
    (structured) state feedback, so it could in principle copy the LQR's gain; the classical
    tuning with an angle integrator gives slower poles (slowest near −0.4 rad/s at the nominal
    rider). Measured (``tests/baselines/test_tracking.py``): 1 m step from rest, nominal rider,
    2 % settling time 4.45 s, 13 mm error left at 10 s (decaying with the slow integrator mode);
    no fall on steps for 40–160 kg (settling 4.2–6.8 s), but on the 1 m, 1 rad/s sine it drops
    riders of 130 kg and more within a second. Slower and costlier than the LQR: the shortfall
    the paper reports for PID.

    Parameters
    ----------
    params, max_force, dt
        Nominal model (used only to check stability), force scale (N), control period (s).
    kp_theta, ki_theta, kd_theta : float
        Angle-loop gains, N/rad, N/(rad·s), N·s/rad.
    kp_x, ki_x, kd_x : float
        Position-loop gains, rad/m, rad/(m·s), rad·s/m.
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
        kd_theta: float = 700.0,
        kp_x: float = 0.06,
        ki_x: float = 0.0,
        kd_x: float = 0.1,
    ) -> None:
        super().__init__(max_force=max_force, dt=dt)
        self.params = check_params(params)
        self.kp_theta = check_positive("kp_theta", kp_theta, "N/rad")
        self.ki_theta = check_nonnegative("ki_theta", ki_theta, "N/(rad·s)")
        self.kd_theta = check_nonnegative("kd_theta", kd_theta, "N·s/rad")
        self.kp_x = check_nonnegative("kp_x", kp_x, "rad/m")
        self.ki_x = check_nonnegative("ki_x", ki_x, "rad/(m·s)")
        self.kd_x = check_nonnegative("kd_x", kd_x, "rad·s/m")

        # Continuous controller; observation o = [x, ẋ, θ, θ̇, r, ṙ]; states [z_θ] (+ [z_x]).
        g_ref = np.array([-self.kp_x, -self.kd_x, 0.0, 0.0, self.kp_x, self.kd_x])  # θ_ref from o
        e_theta = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]) - g_ref  # θ − θ_ref from o
        states = (["z_theta"] if self.ki_theta else []) + (["z_x"] if self.ki_x else [])
        nz = len(states)
        Ac, Bc = np.zeros((nz, nz)), np.zeros((nz, 6))
        Cc = np.zeros((1, nz))
        Dc = (self.kp_theta * e_theta + self.kd_theta * np.eye(6)[3])[None, :]
        if self.ki_x:
            ix = states.index("z_x")
            Bc[ix] = [-1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
            Cc[0, ix] = -self.kp_theta * self.ki_x
        if self.ki_theta:
            it = states.index("z_theta")
            Bc[it] = e_theta
            Cc[0, it] = self.ki_theta
            if self.ki_x:
                Ac[it, states.index("z_x")] = -self.ki_x
        cont = control.ss(Ac, Bc, Cc / self.max_force, Dc / self.max_force)
        disc = control.c2d(cont, self.dt, method="zoh") if nz else cont
        self._Ad = np.asarray(disc.A).reshape(nz, nz)
        self._Bd = np.asarray(disc.B).reshape(nz, 6)
        self._Cd = np.asarray(disc.C).reshape(1, nz)
        self._Dd = np.asarray(disc.D).reshape(1, 6)
        self.state_names = tuple(states)

        # Nominal closed loop: plant (Ad, Bd·F_max) with the observation [s, r, ṙ] at r = ṙ = 0.
        _, _, Ad, Bd = design_model(self.params, self.dt)
        Bp = Bd * self.max_force
        top = np.hstack([Ad + Bp @ self._Dd[:, :4], Bp @ self._Cd])
        bottom = np.hstack([self._Bd[:, :4], self._Ad])
        #: Nominal closed-loop poles (z-plane), plant then integrator states.
        self.poles: FloatArray = np.linalg.eigvals(np.vstack([top, bottom]))
        require_stable("PIDAgent", self.poles, discrete=True)

    def _initial_state(self, obs: FloatArray) -> State | None:
        return (np.zeros((obs.shape[0], len(self.state_names))),)

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        if state is None:  # pragma: no cover - predict always passes a state for stateful agents
            raise RuntimeError("PIDAgent._control needs a state")
        z = state[0]
        action = (z @ self._Cd.T + obs @ self._Dd.T)[:, 0]
        z_next = z @ self._Ad.T + obs @ self._Bd.T
        return action, (z_next,)

    def as_statespace(self) -> Any:
        """The discrete controller the agent runs, at ``dt``: states ``z_theta`` (and ``z_x``), output ``a``."""
        return self._statespace(self._Ad, self._Bd, self._Cd, self._Dd, self.dt)
