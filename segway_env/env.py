"""The Segway-with-rider Gymnasium environment (``Segway-v0``, ``SegwayMeasured-v0``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from segway_env import kernel, kernel_rows
from segway_env.config import DEFAULT_MEASURED_NOISE, ConfigView, EnvConfig
from segway_env.cost import COST_TERMS
from segway_env.disturbances import PushSchedule
from segway_env.episode import (
    FIRST_FILL,
    RESET_OPTIONS,
    SPEED_BOUND,
    ReferenceTables,
    check_options,
    draw_starts,
    shared_time_grid,
)
from segway_env.layout import FELL, FORCE, OUTPUTS, REWARD, constants
from segway_env.references import MixtureReference, Reference

__all__ = ["DEFAULT_MEASURED_NOISE", "RESET_OPTIONS", "SPEED_BOUND", "SegwayEnv"]

FloatArray = NDArray[np.float64]
ObsType = NDArray[np.float32]

#: Steps of the first time grid; it doubles whenever an episode runs past it (no TimeLimit).
_GRID_STEPS = 1024


class SegwayEnv(ConfigView, gym.Env[ObsType, NDArray[np.float32]]):
    """A Segway with a human rider: a rigid rod on a cart (paper §2, corrected; docs/model.md).

    ## Description

    The cart (platform, ``M`` kg) moves along a straight track of ±``track_limit`` m pushed by a
    horizontal force ``F``; the rider (a rod of mass ``m``, centre of mass ``l`` above the pivot)
    must be kept upright while the cart follows a position reference ``r(t)``. The rider mass is
    drawn per episode, so a controller designed for the nominal 100 kg rider meets riders it was not
    designed for. The dynamics are :func:`segway_env.dynamics.segway_rhs`, integrated with RK4
    under zero-order hold over the control period ``dt``.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the normalised force ``a``; the cart force is
    ``F = clip(a, −1, 1) · max_force`` N (default 500 N), then saturated at ``force_limit`` N if
    set. Finite out-of-range actions are clipped; NaN, inf or a shape other than ``(1,)`` raise
    ``ValueError``.

    ## Observation Space

    ``Segway-v0`` (``observe="state"``), ``Box((6,), float32)``, with ``L = track_limit``:

    | Num | Observation          | Min  | Max | Unit  |
    |-----|----------------------|------|-----|-------|
    | 0   | cart position x      | -2L  | 2L  | m     |
    | 1   | cart velocity ẋ      | -50  | 50  | m/s   |
    | 2   | rider tilt θ         | -π   | π   | rad   |
    | 3   | tilt rate θ̇          | -50  | 50  | rad/s |
    | 4   | reference r          | -2L  | 2L  | m     |
    | 5   | reference rate ṙ     | -50  | 50  | m/s   |

    ``SegwayMeasured-v0`` (``observe="measured"``), ``Box((4,), float32)``: the paper's outputs
    ``y = C s + v`` (Eq. 13) with Gaussian noise ``v`` of std ``sensor_noise_std`` (default 5 mm
    and 2 mrad), then the reference:

    | Num | Observation          | Min  | Max | Unit  |
    |-----|----------------------|------|-----|-------|
    | 0   | measured position    | -2L  | 2L  | m     |
    | 1   | measured tilt        | -π   | π   | rad   |
    | 2   | reference r          | -2L  | 2L  | m     |
    | 3   | reference rate ṙ     | -50  | 50  | m/s   |

    θ is measured from the upright, positive leaning forward (towards +x). Observations are
    clipped to the bounds; no state before a fall or a track exit gets near them.

    ## Rewards

    ``reward = −c · dt`` with the cost rate of :class:`segway_env.CostWeights`
    (``c = (x−r)² + 0.1(ẋ−ṙ)² + θ² + 0.1 θ̇² + 4 a²`` by default, ``a = F / max_force`` the applied
    normalised force); a step that ends in a fall also pays ``−fall_penalty`` (default 100).

    ## Starting State

    ``x``, ``ẋ``, ``θ``, ``θ̇`` uniform in ±``initial_state_scale`` (default 0.05 in SI units);
    the rider mass uniform in ``rider_mass_range`` kg (default 60–140 kg; ``None`` keeps
    ``params.m``). ``reset(options=...)`` accepts ``rider_mass`` (kg), ``reference`` (one of
    ``"step"``, ``"sine"``, ``"square"``, ``"random"`` or a reference object) and
    ``initial_state`` (4 floats); any other key is an error. Numbers may be numpy scalars;
    booleans are refused. A reference that returns NaN or inf is refused with a ``ValueError`` when
    it is evaluated (at reset, on the episode's time grid), one beyond the observation bounds gets a
    ``UserWarning``.

    ## Episode End

    - Termination: the rider fell, ``|θ| > fall_angle`` (default 0.6 rad), or the cart left the
      track, ``|x| > track_limit`` (default 5 m).
    - Truncation: only by the ``TimeLimit`` of the registration, 1000 steps (10 s at
      ``dt = 0.01`` s).
    - Stepping after ``terminated=True`` (without a reset) warns once, as CartPole does, and
      returns the terminal observation again with reward 0.0 and ``terminated=True``; the state
      stays where the episode ended.

    ## Info

    ``time`` (s), ``rider_mass`` (kg), ``reference`` (m), ``reference_rate`` (m/s), ``state``
    (true ``[x, ẋ, θ, θ̇]``, float64), ``force`` (applied N), ``push`` (N on the rider), ``cost``
    (the cost-rate terms per s: ``position``, ``velocity``, ``tilt``, ``tilt_rate``, ``effort``).

    ## Arguments

    >>> import gymnasium as gym
    >>> import segway_env
    >>> env = gym.make("Segway-v0", max_force=400.0, rider_mass_range=(80.0, 120.0))
    >>> obs, info = env.reset(seed=0, options={"reference": "step"})
    >>> obs.shape, info["reference"]
    ((6,), 1.0)

    Disturbances are configuration: ``pushes`` (a list of :class:`segway_env.Push` or
    :class:`segway_env.RandomPushes`), ``sensor_noise_std``, ``actuation_delay`` (control periods),
    ``force_limit`` (actuator saturation, N), ``mass_step`` (:class:`segway_env.MassStep`).
    Every keyword is a field of :class:`segway_env.config.EnvConfig` (validated there, with the
    same messages for ``gym.make``); ``SegwayEnv(config=EnvConfig(...))`` takes one whole.

    ## Vectorized environment

    ``gym.make_vec("Segway-v0", num_envs=n)`` builds :class:`segway_env.vector.SegwayVectorEnv`,
    which steps all ``n`` rows in one batch (next-step autoreset) with the same compiled kernel
    (:mod:`segway_env.kernel`): a vector env of one row seeded ``s`` is this env seeded ``s`` bit
    for bit, and every row follows this env's step exactly from the same episode start.
    :class:`segway_env.sb3.SegwaySB3VecEnv` serves it to SB3.

    ## Version History

    - v0: initial release.
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 100}  # noqa: RUF012 - Gymnasium API

    def __init__(self, render_mode: str | None = None, *, config: EnvConfig | None = None, **keywords: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.config = EnvConfig.build(type(self).__name__, config, keywords)
        kernel_rows.warm_up()
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.dt))}
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self._obs_high = self.config.obs_high
        self.observation_space = spaces.Box(-self._obs_high, self._obs_high, dtype=np.float32)
        self._noisy = bool(np.any(self.sensor_noise_std))
        self._meas_dim = 4 if self.observe == "state" else 2
        self._zeros = np.zeros(self._meas_dim)
        self._c = constants(self.config)
        # Per-step lookups kept as plain attributes (the config's properties are calls).
        self._noise_std = self.config.noise_std
        self._mass_step, self._pushed, self._delay_steps = self.mass_step, self.pushes is not None, self.actuation_delay
        self._out = np.zeros(len(OUTPUTS))
        self._obs = np.zeros(self._meas_dim + 2, dtype=np.float32)
        self._tables = ReferenceTables(self.dt, _GRID_STEPS, 2 * self.track_limit)

        self._state = np.zeros(4)
        self._time = 0.0
        # Step index, time grid t_k and the episode's reference on it (a mixture is filled lazily).
        self._k = 0
        self._times = shared_time_grid(self.dt, _GRID_STEPS)
        self._time_list: list[float] = self._times.tolist()
        self._ref_r = np.zeros(len(self._times))
        self._ref_rd = np.zeros(len(self._times))
        self._ref_filled = 0
        self._mixture: tuple[FloatArray, int] | None = None
        self._rider_mass = self.params.m
        self._plant = self.params
        self._reference: Reference = MixtureReference((0.0,), (0.0,), (0.0,), (1.0,))
        self._delay_line = np.zeros(self.actuation_delay)  # ring buffer of the forces not yet applied, N
        self._delay_pos = 0
        self._push_schedule = PushSchedule(None, np.random.default_rng(0))
        self._mass_stepped = False
        self._terminated = False
        self._last: tuple[ObsType, dict[str, Any]] | None = None
        self._renderer: Any = None

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        super().reset(seed=seed)
        start = draw_starts(self.config, self.np_random, [check_options(self.config, options)])
        self._state = start.states[0].copy()
        self._rider_mass = float(start.masses[0])
        self._plant = self.params.with_rider_mass(self._rider_mass)
        self._time = 0.0
        self._k = 0
        self._set_reference(start.references[0], start.mixtures[0], int(start.counts[0]))
        self._delay_line[:] = 0.0
        self._delay_pos = 0
        self._push_schedule = start.schedules[0]
        self._mass_stepped = False
        self._terminated = False
        r, r_dot = self._ref_r[0], self._ref_rd[0]
        z = self.np_random.normal(0.0, 1.0, size=self._meas_dim) if self._noisy else self._zeros
        kernel.observe_single(self._state, z, self._noise_std, r, r_dot, self._obs_high, self._obs)
        x, x_dot, theta, theta_dot = self._state.tolist()
        cost = self.weights.rate_terms(x, x_dot, theta, theta_dot, float(r), float(r_dot), 0.0)
        info = self._info(r, r_dot, force=0.0, push=0.0, cost=cost)
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), info

    def step(self, action: NDArray[np.float32]) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        if type(action) is np.ndarray and action.shape == (1,) and action.dtype.kind == "f":
            a0 = float(action[0])  # the common case, without a conversion
        else:
            a = np.asarray(action)
            if a.shape != (1,):
                raise ValueError(
                    f"action must have shape (1,), got {a.shape}; pass e.g. np.array([0.5], dtype=np.float32)"
                )
            if a.dtype.kind not in "iuf":
                raise ValueError(f"action must hold a real number, got {action!r} (dtype {a.dtype})")
            a0 = float(a[0])
        if a0 - a0 != 0.0:  # NaN or ±inf
            raise ValueError(f"action must be finite, got {a0!r}")
        if self._terminated:
            return self._after_termination()
        mass_step = self._mass_step
        if mass_step is not None and not self._mass_stepped and self._time >= mass_step.time - 1e-12:
            self._mass_stepped = True
            self._rider_mass += mass_step.delta
            self._plant = self.params.with_rider_mass(self._rider_mass)
        push = self._push_schedule.force(self._time) if self._pushed else 0.0

        k = self._k
        if k + 1 >= self._ref_filled:
            self._fill_reference(k + 1)
        z = self.np_random.normal(0.0, 1.0, size=self._meas_dim) if self._noisy else self._zeros
        ref_r, ref_rd = self._ref_r, self._ref_rd
        r1, rd1 = float(ref_r[k + 1]), float(ref_rd[k + 1])
        self._transition(a0, push, float(ref_r[k]), float(ref_rd[k]), r1, rd1, z)
        if self._delay_steps:
            self._delay_pos = (self._delay_pos + 1) % self._delay_steps
        out = self._out.tolist()
        self._k = k + 1
        self._time = self._time_list[k + 1]
        terminated = out[FELL] > 0.0
        self._terminated = terminated
        obs = self._obs.copy()
        info = {
            "time": self._time,
            "rider_mass": self._rider_mass,
            "reference": r1,
            "reference_rate": rd1,
            "state": self._state.copy(),
            "force": out[FORCE],
            "push": push,
            "cost": dict(zip(COST_TERMS, out, strict=False)),
        }
        if terminated:
            self._last = (obs, info)
        if self.render_mode == "human":
            self.render()
        return obs, out[REWARD], terminated, False, info

    def _transition(
        self, action: float, push: float, r: float, rd: float, r1: float, rd1: float, z: FloatArray
    ) -> None:
        """One control period of the normalised ``action``: advance ``self._state`` and the delay line
        (not its position); fill ``self._out`` (:data:`segway_env.layout.OUTPUTS`) and ``self._obs``.

        The integration hook of :meth:`step`: the compiled :func:`segway_env.kernel.step_single`
        (RK4 of :mod:`segway_env.dynamics`, the vector env's very code); another backend
        (``SegwayRigid-v0``) overrides it and keeps everything else of the step.
        """
        kernel.step_single(
            action, self._state, push, r, rd, r1, rd1, self._rider_mass, self._c, self._delay_line, self._delay_pos,
            z, self._noise_std, self._obs_high, self._out, self._obs,
        )  # fmt: skip

    def _after_termination(self) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        if self._last is None:  # pragma: no cover - set by the terminating step
            raise RuntimeError("call reset() before step()")
        obs, info = self._last
        if not info.get("stepped_after_termination"):
            gym.logger.warn(
                "You are calling 'step()' even though this environment has already returned terminated = True. "
                "Call 'reset()' once you receive 'terminated = True': until then step() returns the terminal "
                "observation with reward 0.0 and terminated = True, and the state stays where it ended."
            )
            info = {**info, "stepped_after_termination": True}
            self._last = (obs, info)
        return obs.copy(), 0.0, True, False, dict(info)

    def _set_reference(self, reference: Reference | None, mix: FloatArray, count: int) -> None:
        """Point the episode's reference table at ``reference`` or at the mixture ``mix`` (``count`` segments)."""
        if reference is None:
            self._mixture = (mix, count)  # evaluated by the kernel (no reference object needed)
            self._ref_r = np.zeros(len(self._times))
            self._ref_rd = np.zeros(len(self._times))
            self._ref_filled = 0
            self._fill_reference(0)
        else:
            self._mixture = None
            self._reference = reference
            if len(self._tables) > 64:  # one episode needs one table: drop the ones of past episodes
                self._tables = ReferenceTables(self.dt, len(self._times) - 1, 2 * self.track_limit)
            j = self._tables.index(reference)
            self._ref_r, self._ref_rd = self._tables.r[j], self._tables.rd[j]
            self._ref_filled = len(self._times)

    def _fill_reference(self, needed: int) -> None:
        """Evaluate the episode's reference on the time grid so that step index ``needed`` is covered."""
        if needed >= len(self._times):  # no TimeLimit: the episode outgrew the grid
            steps = len(self._times) - 1
            while steps < needed:
                steps *= 2
            self._times = shared_time_grid(self.dt, steps)
            self._time_list = self._times.tolist()
            self._tables = ReferenceTables(self.dt, steps, 2 * self.track_limit)
            if self._mixture is None:
                j = self._tables.index(self._reference)
                self._ref_r, self._ref_rd = self._tables.r[j], self._tables.rd[j]
                self._ref_filled = len(self._times)
                return
            self._ref_r = np.concatenate([self._ref_r[: self._ref_filled], np.zeros(steps + 1 - self._ref_filled)])
            self._ref_rd = np.concatenate([self._ref_rd[: self._ref_filled], np.zeros(steps + 1 - self._ref_filled)])
        if self._mixture is None:
            return
        mix, count = self._mixture
        start = self._ref_filled
        stop = len(self._times) if start else min(len(self._times), max(needed + 1, FIRST_FILL))
        r, rd = kernel.mixture_table(self._times[start:stop], mix, count)
        self._ref_r[start:stop] = r
        self._ref_rd[start:stop] = rd
        self._ref_filled = stop

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            gym.logger.warn(
                'render() called without a render_mode; pass render_mode="rgb_array" or "human" to gym.make'
            )
            return None
        if self._renderer is None:
            from segway_env.rendering import SegwayRenderer

            self._renderer = SegwayRenderer(
                self.render_mode, self.track_limit, self.params.l, self.metadata["render_fps"]
            )
        frame: NDArray[np.uint8] | None = self._renderer.draw(
            self._state, float(self._ref_r[self._k]), self._rider_mass
        )
        return frame

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ internals
    @property
    def state(self) -> FloatArray:
        """A copy of the true state ``[x, ẋ, θ, θ̇]`` (float64)."""
        return self._state.copy()

    @property
    def rider_mass(self) -> float:
        """The rider mass of the current episode, kg (after any mass step)."""
        return self._rider_mass

    def _info(self, r: float, r_dot: float, *, force: float, push: float, cost: dict[str, float]) -> dict[str, Any]:
        return {
            "time": self._time,
            "rider_mass": self._rider_mass,
            "reference": float(r),
            "reference_rate": float(r_dot),
            "state": self._state.copy(),
            "force": float(force),
            "push": float(push),
            "cost": cost,
        }
