"""The Segway-with-rider Gymnasium environment (``Segway-v0``, ``SegwayMeasured-v0``)."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from segway_env.cost import CostWeights
from segway_env.disturbances import MassStep, Push, PushSchedule, RandomPushes
from segway_env.dynamics import rk4_step_scalar
from segway_env.episode import (
    RESET_OPTIONS,
    SPEED_BOUND,
    EpisodeConfig,
    check_reference,
    evaluate_reference,
    next_fill,
    shared_time_grid,
    start_episode,
)
from segway_env.params import MassRange, SegwayParams
from segway_env.references import Reference, make_reference

__all__ = ["DEFAULT_MEASURED_NOISE", "RESET_OPTIONS", "SPEED_BOUND", "SegwayEnv"]

FloatArray = NDArray[np.float64]
ObsType = NDArray[np.float32]

#: Default sensor noise of ``SegwayMeasured-v0``: std of the cart position (m) and tilt (rad).
DEFAULT_MEASURED_NOISE = (0.005, 0.002)
#: Steps of the first time grid; it doubles whenever an episode runs past it (no TimeLimit).
_GRID_STEPS = 1024


def _positive(name: str, value: float, hint: str = "") -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}{hint}")
    return float(value)


class SegwayEnv(gym.Env[ObsType, NDArray[np.float32]]):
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
    ``initial_state`` (4 floats); any other key is an error.

    ## Episode End

    - Termination: the rider fell, ``|θ| > fall_angle`` (default 0.6 rad), or the cart left the
      track, ``|x| > track_limit`` (default 5 m).
    - Truncation: only by the ``TimeLimit`` of the registration, 1000 steps (10 s at
      ``dt = 0.01`` s).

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

    ## Vectorized environment

    ``gym.make_vec("Segway-v0", num_envs=n)`` builds :class:`segway_env.vector.SegwayVectorEnv`,
    which steps all ``n`` rows in one batch (next-step autoreset); row ``i`` reproduces this env
    reset with ``seed + i`` bit for bit. :class:`segway_env.sb3.SegwaySB3VecEnv` serves it to SB3.

    ## Version History

    - v0: initial release.
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 100}  # noqa: RUF012 - Gymnasium API

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        params: SegwayParams | None = None,
        rider_mass_range: MassRange | tuple[float, float] | None = (60.0, 140.0),
        observe: Literal["state", "measured"] = "state",
        reference: str | Reference = "random",
        dt: float = 0.01,
        substeps: int = 1,
        max_force: float = 500.0,
        force_limit: float | None = None,
        weights: CostWeights | None = None,
        fall_angle: float = 0.6,
        track_limit: float = 5.0,
        fall_penalty: float = 100.0,
        initial_state_scale: float = 0.05,
        sensor_noise_std: float | Sequence[float] | None = None,
        actuation_delay: int = 0,
        pushes: Sequence[Push] | RandomPushes | None = None,
        mass_step: MassStep | None = None,
        horizon: float = 10.0,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        if params is not None and not isinstance(params, SegwayParams):
            raise TypeError(f"params must be a SegwayParams, got {type(params).__name__}")
        self.params = params or SegwayParams()
        if isinstance(rider_mass_range, tuple):
            rider_mass_range = MassRange(*rider_mass_range)
        self.rider_mass_range = rider_mass_range
        if observe not in ("state", "measured"):
            raise ValueError(f"observe must be 'state' or 'measured', got {observe!r}")
        self.observe = observe
        self._reference_spec = check_reference(reference)
        self.dt = _positive("dt", dt, " s")
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
        self.substeps = substeps
        self.max_force = _positive("max_force", max_force, " N; e.g. max_force=500.0")
        self.force_limit = None if force_limit is None else _positive("force_limit", force_limit, " N")
        self.weights = weights or CostWeights()
        self.fall_angle = _positive("fall_angle", fall_angle, " rad")
        self.track_limit = _positive("track_limit", track_limit, " m")
        if not (math.isfinite(fall_penalty) and fall_penalty >= 0):
            raise ValueError(f"fall_penalty must be finite and >= 0, got {fall_penalty!r}")
        self.fall_penalty = float(fall_penalty)
        if not (math.isfinite(initial_state_scale) and initial_state_scale >= 0):
            raise ValueError(f"initial_state_scale must be finite and >= 0, got {initial_state_scale!r}")
        self.initial_state_scale = float(initial_state_scale)
        self.sensor_noise_std = self._check_noise(sensor_noise_std)
        if not (isinstance(actuation_delay, int) and actuation_delay >= 0):
            raise ValueError(f"actuation_delay must be an integer >= 0 (control periods), got {actuation_delay!r}")
        self.actuation_delay = actuation_delay
        if pushes is not None and not isinstance(pushes, RandomPushes):
            pushes = tuple(pushes)
            if not all(isinstance(p, Push) for p in pushes):
                raise TypeError("pushes must be a RandomPushes or a sequence of Push")
        self.pushes = pushes
        if mass_step is not None and not isinstance(mass_step, MassStep):
            raise TypeError(f"mass_step must be a MassStep or None, got {type(mass_step).__name__}")
        self.mass_step = mass_step
        self.horizon = _positive("horizon", horizon, " s (used to draw random references)")
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.dt))}

        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        state_high = np.array([2 * self.track_limit, SPEED_BOUND, math.pi, SPEED_BOUND])
        self._state_high = state_high
        meas_high = state_high if observe == "state" else state_high[[0, 2]]
        self._obs_high = np.concatenate([meas_high, [2 * self.track_limit, SPEED_BOUND]]).astype(np.float32)
        self.observation_space = spaces.Box(-self._obs_high, self._obs_high, dtype=np.float32)
        self._neg_obs_high = -self._obs_high
        self._noisy = bool(np.any(self.sensor_noise_std))
        #: The validated settings that start an episode, shared with the vector env.
        self.episode_config = EpisodeConfig(
            params=self.params,
            rider_mass_range=self.rider_mass_range,
            reference=self._reference_spec,
            initial_state_scale=self.initial_state_scale,
            track_limit=self.track_limit,
            fall_angle=self.fall_angle,
            horizon=self.horizon,
            pushes=self.pushes,
            mass_step=self.mass_step,
        )

        self._state = np.zeros(4)
        self._time = 0.0
        # Step index of the episode, the time grid t_k and the lazily filled reference table r(t_k).
        self._k = 0
        self._times = shared_time_grid(self.dt, _GRID_STEPS)
        self._ref_r = np.zeros(len(self._times))
        self._ref_rd = np.zeros(len(self._times))
        self._ref_filled = 0
        self._rider_mass = self.params.m
        self._plant = self.params
        self._reference: Reference = make_reference("step", np.random.default_rng(0))
        self._delay_line: deque[float] = deque()
        self._push_schedule = PushSchedule(None, np.random.default_rng(0))
        self._mass_stepped = False
        self._renderer: Any = None

    # ------------------------------------------------------------------ validation helpers
    @staticmethod
    def _check_reference(reference: object) -> str | Reference:
        return check_reference(reference)

    def _check_noise(self, std: float | Sequence[float] | None) -> FloatArray:
        n = 4 if self.observe == "state" else 2
        if std is None:
            arr = np.zeros(4) if self.observe == "state" else np.asarray(DEFAULT_MEASURED_NOISE)
        else:
            arr = (
                np.broadcast_to(np.asarray(std, dtype=np.float64), (n,)).copy()
                if np.ndim(std) == 0
                else np.asarray(std, dtype=np.float64)
            )
        if arr.shape != (n,):
            raise ValueError(
                f"sensor_noise_std must be a float or {n} floats for observe={self.observe!r}, got shape {arr.shape}"
            )
        if not (np.all(np.isfinite(arr)) and np.all(arr >= 0)):
            raise ValueError(f"sensor_noise_std must be finite and >= 0, got {arr.tolist()}")
        return arr

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        super().reset(seed=seed)
        episode = start_episode(self.episode_config, self.np_random, options)
        state, mass = episode.state, episode.rider_mass
        self._reference = episode.reference
        self._state = state
        self._time = 0.0
        self._rider_mass = mass
        self._plant = self.params.with_rider_mass(mass)
        self._delay_line = deque([0.0] * self.actuation_delay)
        self._push_schedule = episode.push_schedule
        self._mass_stepped = False
        self._k = 0
        self._ref_filled = 0
        self._fill_reference(0)
        r, r_dot = self._ref_r[0], self._ref_rd[0]
        obs = self._observation(r, r_dot)
        info = self._info(r, r_dot, force=0.0, push=0.0, cost=self._cost(r, r_dot, 0.0))
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: NDArray[np.float32]) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        if type(action) is np.ndarray and action.shape == (1,) and action.dtype.kind == "f":
            a0 = float(action[0])  # the common case, without a conversion
        else:
            a = np.asarray(action, dtype=np.float64)
            if a.shape != (1,):
                raise ValueError(
                    f"action must have shape (1,), got {a.shape}; pass e.g. np.array([0.5], dtype=np.float32)"
                )
            a0 = float(a[0])
        if not math.isfinite(a0):
            raise ValueError(f"action must be finite, got {a0!r}")
        force = min(max(a0, -1.0), 1.0) * self.max_force
        if self.force_limit is not None:
            force = min(max(force, -self.force_limit), self.force_limit)
        if self.actuation_delay:
            self._delay_line.append(force)
            force = self._delay_line.popleft()
        if self.mass_step is not None and not self._mass_stepped and self._time >= self.mass_step.time - 1e-12:
            self._mass_stepped = True
            self._rider_mass += self.mass_step.delta
            self._plant = self.params.with_rider_mass(self._rider_mass)
        push = self._push_schedule.force(self._time)

        # Cost of the period, evaluated at its start (state, reference and held force).
        k = self._k
        if k + 1 >= self._ref_filled:
            self._fill_reference(k + 1)
        r, r_dot = self._ref_r[k], self._ref_rd[k]
        cost = self._cost(r, r_dot, force / self.max_force)
        reward = -self.dt * float(sum(cost.values()))

        self._advance(force, push)
        self._k = k + 1
        self._time = float(self._times[k + 1])
        x, x_dot, theta, theta_dot = self._state.tolist()
        finite = math.isfinite(x) and math.isfinite(x_dot) and math.isfinite(theta) and math.isfinite(theta_dot)
        terminated = (not finite) or abs(theta) > self.fall_angle or abs(x) > self.track_limit
        if terminated:
            reward -= self.fall_penalty
        if not finite:  # cannot happen for finite inputs within a fall; guard the API anyway
            self._state = np.nan_to_num(self._state, nan=0.0, posinf=1e6, neginf=-1e6)
        r, r_dot = self._ref_r[k + 1], self._ref_rd[k + 1]
        obs = self._observation(r, r_dot)
        info = self._info(r, r_dot, force=force, push=push, cost=cost)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, info

    def _advance(self, force: float, push: float) -> None:
        """Advance ``self._state`` by one control period ``dt`` with the held force ``force`` and push ``push`` (N).

        The integration hook of :meth:`step`: RK4 of the equations of :mod:`segway_env.dynamics`,
        on Python floats (:func:`~segway_env.dynamics.rk4_step_scalar`, bit-identical to the batched
        :func:`~segway_env.dynamics.rk4_step` the vector env uses); another backend
        (``SegwayRigid-v0``) overrides it and keeps everything else of the step.
        """
        self._state = np.array(rk4_step_scalar(self._state.tolist(), force, push, self.dt, self._plant, self.substeps))

    def _cost(self, r: float, r_dot: float, action: float) -> dict[str, float]:
        """Cost-rate terms (per s) of the current state, as floats (the same bits as the vector env's rows)."""
        x, x_dot, theta, theta_dot = self._state.tolist()
        return self.weights.rate_terms(x, x_dot, theta, theta_dot, float(r), float(r_dot), float(action))  # type: ignore[no-any-return]

    def _fill_reference(self, needed: int) -> None:
        """Evaluate the episode's reference on the time grid so that step index ``needed`` is covered."""
        if needed >= len(self._times):  # no TimeLimit: the episode outgrew the grid
            steps = len(self._times) - 1
            while steps < needed:
                steps *= 2
            self._times = shared_time_grid(self.dt, steps)
            self._ref_r = np.concatenate([self._ref_r[: self._ref_filled], np.zeros(steps + 1 - self._ref_filled)])
            self._ref_rd = np.concatenate([self._ref_rd[: self._ref_filled], np.zeros(steps + 1 - self._ref_filled)])
        start = self._ref_filled
        stop = next_fill(start, needed, len(self._times))
        r, r_dot = evaluate_reference(self._reference, self._times[start:stop])
        self._ref_r[start:stop] = r
        self._ref_rd[start:stop] = r_dot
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
        r, _ = self._reference(self._time)
        frame: NDArray[np.uint8] | None = self._renderer.draw(self._state, float(r), self._rider_mass)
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

    def _observation(self, r: float, r_dot: float) -> ObsType:
        s = self._state
        meas = s if self.observe == "state" else s[[0, 2]]
        if self._noisy:
            meas = meas + self.np_random.normal(0.0, 1.0, size=meas.shape) * self.sensor_noise_std
        n = len(meas)
        obs64 = np.empty(n + 2)
        obs64[:n] = meas
        obs64[n] = r
        obs64[n + 1] = r_dot
        # The bounds lie beyond every non-terminal state; clipping acts only after a fall.
        obs = obs64.astype(np.float32)
        np.maximum(obs, self._neg_obs_high, out=obs)
        np.minimum(obs, self._obs_high, out=obs)
        return obs

    def _info(self, r: float, r_dot: float, *, force: float, push: float, cost: dict[str, Any]) -> dict[str, Any]:
        return {
            "time": self._time,
            "rider_mass": self._rider_mass,
            "reference": float(r),
            "reference_rate": float(r_dot),
            "state": self._state.copy(),
            "force": float(force),
            "push": float(push),
            "cost": {k: float(v) for k, v in cost.items()},
        }
