"""``SegwayVectorEnv``: a native, batched :class:`gymnasium.vector.VectorEnv` of the Segway with a rider.

The ``vector_entry_point`` of ``Segway-v0`` and ``SegwayMeasured-v0``:
``gym.make_vec("Segway-v0", num_envs=1024)`` builds it. All rows are integrated at once by
:func:`segway_env.dynamics.rk4_step` with a per-row rider mass (the mapping form of the
parameters); nothing of the model is copied here.

Equivalence with the single env
-------------------------------
Row ``i`` owns a generator seeded exactly as ``SegwayEnv.reset(seed=seed + i)`` seeds its
``np_random``, and draws from it in the single env's order (episode start in
:func:`segway_env.episode.start_episode`, then the observation noise of each step, interleaved
with random pushes). Every floating-point operation on a row is the one the single env performs
on its scalars, in the same order, so row ``i`` reproduces ``gym.make(id, ...)`` reset with
``seed + i`` **bit for bit** (observations, rewards, terminations, truncations and ``info``), as
``tests/segway_env/test_vector.py`` checks against :class:`gymnasium.vector.SyncVectorEnv`.
This rests on numpy computing ``sin``/``cos`` of an element independently of the array it sits
in (true of its float64 loops; a platform where it is not would differ in the last bits), and on
the single env squaring its cost terms as array elements like the rows do (``SegwayEnv._cost``:
a float64 *scalar* square goes through libm ``pow`` and is off by one ulp about once in a
thousand).

Speed
-----
Per step the cost is a few dozen numpy operations on ``(n, 4)`` arrays, independent of ``n`` in
Python overhead. Per-row Python work is confined to episode starts (the draws must come from each
row's own generator), to refilling each row's noise buffer every :data:`NOISE_CHUNK` steps, and,
only with :class:`~segway_env.RandomPushes`, to one push query per row and step.

Memory: each row keeps its episode's reference on the time grid, ``2 × (max_episode_steps + 1)``
float64 (16 KB per row with the registration's 1000 steps, 64 MB at 4096 rows).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Literal, cast

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from segway_env.cost import CostWeights
from segway_env.disturbances import MassStep, Push, PushSchedule, RandomPushes
from segway_env.dynamics import rk4_step
from segway_env.env import SegwayEnv
from segway_env.episode import (
    evaluate_reference,
    fixed_push_table,
    next_fill,
    shared_time_grid,
    start_episode,
)
from segway_env.params import MassRange, SegwayParams
from segway_env.references import Reference

__all__ = ["NOISE_CHUNK", "SegwayVectorEnv"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
ObsArray = NDArray[np.float32]

#: Control periods of observation noise drawn ahead per row (one draw per row every chunk).
NOISE_CHUNK = 256
#: Steps of the time grid when there is no ``max_episode_steps``; it doubles on demand.
_GRID_STEPS = 1024
_COST_KEYS = ("position", "velocity", "tilt", "tilt_rate", "effort")


class SegwayVectorEnv(VectorEnv[ObsArray, NDArray[np.float32], NDArray[Any]]):
    """``num_envs`` Segway-with-rider environments stepped as one batch (next-step autoreset).

    Each sub-environment is :class:`segway_env.SegwayEnv` with the same keyword arguments
    (same spaces, reward, references, rider-mass randomisation, pushes, mass step, noise, delay
    and saturation) followed by a ``TimeLimit`` of ``max_episode_steps``.

    Parameters
    ----------
    num_envs : int
        Number of sub-environments, >= 1.
    max_episode_steps : int or None
        Truncation after this many steps (the registration's 1000); None never truncates.
    autoreset_mode : AutoresetMode or str
        ``NEXT_STEP`` (default, Gymnasium's): the step after a done row returns that row's reset
        observation with reward 0. ``SAME_STEP``: a done row is reset within the step and its
        last observation and info go to ``info["final_obs"]`` / ``info["final_info"]`` (what
        SB3's ``VecEnv`` needs; see :mod:`segway_env.sb3`).
    render_mode : None
        Rendering is not batched; render a single env (``gym.make``) or a ``SyncVectorEnv``.
    params, rider_mass_range, observe, reference, dt, substeps, max_force, force_limit, weights, \
fall_angle, track_limit, fall_penalty, initial_state_scale, sensor_noise_std, actuation_delay, \
pushes, mass_step, horizon
        As :class:`segway_env.SegwayEnv` (validated by it, with its messages).

    Examples
    --------
    >>> import gymnasium as gym
    >>> import numpy as np
    >>> import segway_env
    >>> envs = gym.make_vec("Segway-v0", num_envs=8)
    >>> obs, info = envs.reset(seed=0)
    >>> obs.shape, info["rider_mass"].shape
    ((8, 6), (8,))
    >>> obs, reward, terminated, truncated, info = envs.step(np.zeros((8, 1), dtype=np.float32))
    >>> reward.dtype, terminated.shape
    (dtype('float64'), (8,))
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012 - Gymnasium API

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = 1000,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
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
        if not (isinstance(num_envs, int) and not isinstance(num_envs, bool) and num_envs >= 1):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if max_episode_steps is not None and not (
            isinstance(max_episode_steps, int) and not isinstance(max_episode_steps, bool) and max_episode_steps >= 1
        ):
            raise ValueError(
                f"max_episode_steps must be an integer >= 1 or None (no truncation), got {max_episode_steps!r}"
            )
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(
                f"autoreset_mode must be AutoresetMode.NEXT_STEP or AutoresetMode.SAME_STEP, got {autoreset_mode!r}"
            )
        if render_mode is not None:
            raise ValueError(
                f"render_mode must be None for SegwayVectorEnv, got {render_mode!r}; to watch episodes use "
                'gym.make("Segway-v0", render_mode="rgb_array") or gym.make_vec(..., vectorization_mode="sync")'
            )
        # One single env validates every argument (with its messages) and defines the spaces.
        template = SegwayEnv(
            params=params,
            rider_mass_range=rider_mass_range,
            observe=observe,
            reference=reference,
            dt=dt,
            substeps=substeps,
            max_force=max_force,
            force_limit=force_limit,
            weights=weights,
            fall_angle=fall_angle,
            track_limit=track_limit,
            fall_penalty=fall_penalty,
            initial_state_scale=initial_state_scale,
            sensor_noise_std=sensor_noise_std,
            actuation_delay=actuation_delay,
            pushes=pushes,
            mass_step=mass_step,
            horizon=horizon,
        )
        self._template = template
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.autoreset_mode = mode
        self.render_mode = None
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.single_observation_space = template.observation_space
        self.single_action_space = template.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

        cfg = template.episode_config
        self._config = cfg
        self.params = template.params
        self.observe = template.observe
        self.dt = template.dt
        self.substeps = template.substeps
        self.max_force = template.max_force
        self.force_limit = template.force_limit
        self.weights = template.weights
        self.fall_angle = template.fall_angle
        self.track_limit = template.track_limit
        self.fall_penalty = template.fall_penalty
        self.sensor_noise_std = template.sensor_noise_std
        self.actuation_delay = template.actuation_delay
        self.pushes = template.pushes
        self.mass_step = template.mass_step
        self._obs_high = cast(spaces.Box, template.observation_space).high
        self._meas_dim = 4 if self.observe == "state" else 2
        self._noisy = bool(np.any(self.sensor_noise_std))
        self._random_pushes = isinstance(self.pushes, RandomPushes)
        # Random pushes draw from the generator between noise draws: noise is then drawn per step.
        self._chunked_noise = self._noisy and not self._random_pushes

        n = num_envs
        steps = max_episode_steps if max_episode_steps is not None else _GRID_STEPS
        self._times = shared_time_grid(self.dt, steps)
        self._push_table: FloatArray | None = None
        self._update_push_table()
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._states = np.zeros((n, 4))
        self._k = np.zeros(n, dtype=np.int64)
        self._masses = np.full(n, self.params.m)
        self._mass_stepped = np.zeros(n, dtype=np.bool_)
        self._references: list[Reference | None] = [None] * n
        self._schedules: list[PushSchedule | None] = [None] * n
        # r(t_k) and ṙ(t_k) of every row's episode ([row, k]), and both at each row's current k.
        self._ref_r = np.zeros((n, len(self._times)))
        self._ref_rd = np.zeros((n, len(self._times)))
        self._r_now = np.zeros(n)
        self._rd_now = np.zeros(n)
        self._rows = np.arange(n)
        self._row_offsets = self._rows * len(self._times)
        self._ref_filled = np.zeros(n, dtype=np.int64)
        self._delay = np.zeros((n, self.actuation_delay))
        self._delay_pos = 0
        chunk = NOISE_CHUNK if self._chunked_noise else 0
        self._noise = np.zeros((n, chunk, self._meas_dim))
        self._noise_pos = np.full(n, chunk, dtype=np.int64)
        self._noise_saved: list[dict[str, Any] | None] = [None] * n
        self._obs = np.zeros((n, self._meas_dim + 2), dtype=np.float32)
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._started = False
        self._params_map: dict[str, Any] = {
            "M": self.params.M,
            "m": self._masses,
            "b": self.params.b,
            "l": self.params.l,
            "I": self.params.I,
            "g": self.params.g,
        }

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsArray, dict[str, Any]]:
        """Reset the sub-environments; ``seed`` as :class:`gymnasium.vector.SyncVectorEnv` takes it.

        ``seed`` is None (fresh entropy, or carry on with each row's generator), an int (row ``i``
        gets ``seed + i``) or a sequence of ``num_envs`` ints or Nones. ``options`` are those of
        :meth:`segway_env.SegwayEnv.reset`, applied to every reset row, plus ``reset_mask`` (bool
        array ``(num_envs,)``) to reset only some rows.
        """
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        elif isinstance(seed, Sequence):
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(
                    f"seed must be None, an int or a sequence of num_envs={n} ints or Nones, got length {len(seeds)}"
                )
        else:
            raise TypeError(f"seed must be None, an int or a sequence of ints, got {type(seed).__name__}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            rows = np.arange(n)
        else:
            if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (n,)):
                raise ValueError(
                    f"options['reset_mask'] must be a numpy bool array of shape ({n},), got {mask!r}; "
                    "e.g. np.array([True, False, ...])"
                )
            rows = np.flatnonzero(mask)
            if len(rows) == 0:
                raise ValueError("options['reset_mask'] must select at least one row")
        return self.reset_rows(rows, [seeds[i] for i in rows], [options] * len(rows))

    def reset_rows(
        self,
        rows: NDArray[np.int64],
        seeds: Sequence[int | None],
        options: Sequence[Mapping[str, Any] | None],
    ) -> tuple[ObsArray, dict[str, Any]]:
        """Reset ``rows`` with one seed and one options mapping per row (what SB3's ``VecEnv`` needs).

        Returns the observations of every row and the ``info`` of the reset rows (masks elsewhere False).
        """
        rows = np.asarray(rows, dtype=np.int64)
        if rows.ndim != 1 or len(rows) == 0 or rows.min() < 0 or rows.max() >= self.num_envs:
            raise ValueError(f"rows must be a non-empty 1-D array of row indices in [0, {self.num_envs}), got {rows!r}")
        if len(seeds) != len(rows) or len(options) != len(rows):
            raise ValueError(
                f"reset_rows needs one seed and one options entry per row, got {len(rows)} rows, "
                f"{len(seeds)} seeds and {len(options)} options"
            )
        if len(np.unique(rows)) != len(rows):
            raise ValueError(f"rows must not repeat a row, got {rows.tolist()}")
        if not self._started and len(rows) != self.num_envs:
            raise ValueError("the first reset must reset every row; call reset() without reset_mask first")
        z = self._reset_rows(rows, seeds, options)
        self._started = True
        self._autoreset[rows] = False
        obs = self._observe(rows, z)
        self._obs[rows] = obs
        r, rd = self._ref_r[rows, 0], self._ref_rd[rows, 0]
        self._r_now[rows], self._rd_now[rows] = r, rd
        cost = self.weights.terms(self._states[rows], r, rd, 0.0)
        info = self._info_rows(rows, self._k[rows], r, rd, np.zeros(len(rows)), np.zeros(len(rows)), cost)
        return self._obs.copy(), info

    def step(self, actions: NDArray[np.float32]) -> tuple[ObsArray, FloatArray, BoolArray, BoolArray, dict[str, Any]]:
        """Step every row with ``actions`` of shape ``(num_envs, 1)`` (normalised forces, clipped to ±1)."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (n, 1):
            if a.shape == (n,):
                a = a[:, None]
            else:
                raise ValueError(
                    f"actions must have shape ({n}, 1), got {a.shape}; pass e.g. np.zeros(({n}, 1), dtype=np.float32)"
                )
        if not np.all(np.isfinite(a)):
            bad = np.flatnonzero(~np.isfinite(a[:, 0]))
            raise ValueError(f"actions must be finite, got non-finite values in rows {bad[:10].tolist()}")
        resetting = self._autoreset.copy()
        active = ~resetting
        any_reset = bool(resetting.any())

        force = np.clip(a[:, 0], -1.0, 1.0) * self.max_force
        if self.force_limit is not None:
            force = np.clip(force, -self.force_limit, self.force_limit)
        if self.actuation_delay:
            applied = self._delay[:, self._delay_pos].copy()
            self._delay[:, self._delay_pos] = force
            self._delay_pos = (self._delay_pos + 1) % self.actuation_delay
            force = applied
        k = self._k
        # Index of the reference each row needs by the end of the step (rows being reset need none).
        needed = np.where(active, k + 1, 0) if any_reset else k + 1
        if needed.max() >= len(self._times):
            self._grow(int(needed.max()))
        t0 = self._times[k]
        if self.mass_step is not None:
            steps_now = active & ~self._mass_stepped & (t0 >= self.mass_step.time - 1e-12)
            if steps_now.any():
                self._mass_stepped |= steps_now
                self._masses[steps_now] += self.mass_step.delta
        push = self._pushes(active, t0)

        self._ensure_reference(needed)
        r0, rd0 = self._r_now, self._rd_now
        cost = self.weights.terms(self._states, r0, rd0, force / self.max_force)
        reward: FloatArray = -self.dt * np.asarray(sum(cost.values()), dtype=np.float64)

        with np.errstate(all="ignore"):  # rows being reset may hold a stale terminal state
            new = rk4_step(self._states, np.stack([force, push], axis=1), self.dt, self._params_map, self.substeps)
        # column by column: np.isfinite(new).all(axis=1) costs ten times more on (n, 4)
        finite = np.isfinite(new[:, 0]) & np.isfinite(new[:, 1]) & np.isfinite(new[:, 2]) & np.isfinite(new[:, 3])
        terminated = ~finite | (np.abs(new[:, 2]) > self.fall_angle) | (np.abs(new[:, 0]) > self.track_limit)
        if any_reset:
            terminated &= active
        reward[terminated] -= self.fall_penalty
        if not finite.all():
            new[~finite] = np.nan_to_num(new[~finite], nan=0.0, posinf=1e6, neginf=-1e6)
        if any_reset:
            self._states = np.where(active[:, None], new, self._states)
            k = self._k = k + active
        else:
            self._states = new
            k = self._k = k + 1
        if self.max_episode_steps is not None:
            truncated = k >= self.max_episode_steps
            if any_reset:
                truncated &= active
        else:
            truncated = np.zeros(n, dtype=np.bool_)

        flat = self._row_offsets + k
        r1, rd1 = np.take(self._ref_r, flat), np.take(self._ref_rd, flat)
        if any_reset:
            rows = np.flatnonzero(active)
            self._obs[rows] = self._observe(rows, self._step_noise(rows), r1[rows], rd1[rows])
            reward[resetting] = 0.0
            info_force, info_push = np.where(active, force, 0.0), np.where(active, push, 0.0)
        else:
            self._obs = self._observe(self._rows, self._step_noise(self._rows), r1, rd1)
            info_force, info_push = force, push

        done = terminated | truncated
        final: dict[str, Any] | None = None
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            d = np.flatnonzero(done)
            final = {
                "obs": self._obs[d].copy(),
                "info": self._info_rows(
                    d, k[d], r1[d], rd1[d], info_force[d], info_push[d], {key: v[d] for key, v in cost.items()}
                ),
                "rows": d,
            }
            resetting = done
        if resetting.any():
            rr = np.flatnonzero(resetting)
            zr = self._reset_rows(rr, [None] * len(rr), [None] * len(rr))
            self._obs[rr] = self._observe(rr, zr)
            r1[rr], rd1[rr] = self._ref_r[rr, 0], self._ref_rd[rr, 0]
            info_force[rr] = 0.0
            info_push[rr] = 0.0
            reset_cost = self.weights.terms(self._states[rr], r1[rr], rd1[rr], 0.0)
            for key in _COST_KEYS:
                cost[key] = np.where(resetting, 0.0, cost[key])
                cost[key][rr] = reset_cost[key]
        self._r_now, self._rd_now = r1, rd1
        info = self._info_rows(self._rows, self._k, r1, rd1, info_force, info_push, cost)
        if final is not None:
            self._add_final(info, final)
            self._autoreset[:] = False
        else:
            self._autoreset = done
        return self._obs.copy(), reward, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release (no processes, no renderer)."""

    # ------------------------------------------------------------------ read-only views
    @property
    def states(self) -> FloatArray:
        """A copy of the true states ``[x, ẋ, θ, θ̇]`` of every row, ``(num_envs, 4)`` float64."""
        return self._states.copy()

    @property
    def rider_masses(self) -> FloatArray:
        """The rider mass of every row's current episode, kg (after any mass step)."""
        return self._masses.copy()

    @property
    def np_randoms(self) -> tuple[np.random.Generator | None, ...]:
        """Each row's generator (the ``np_random`` of the matching single env)."""
        return tuple(self._rngs)

    # ------------------------------------------------------------------ internals
    def _reset_rows(
        self, rows: NDArray[np.int64], seeds: Sequence[int | None], options: Sequence[Mapping[str, Any] | None]
    ) -> FloatArray | None:
        """Start a new episode on ``rows``; return their reset-observation noise (or None)."""
        z = np.zeros((len(rows), self._meas_dim)) if self._noisy else None
        for j, (i, seed, opts) in enumerate(zip(rows.tolist(), seeds, options, strict=True)):
            rng = self._rngs[i]
            if seed is not None or rng is None:
                rng, _ = seeding.np_random(None if seed is None else int(seed))
                self._rngs[i] = rng
                self._noise_saved[i] = None
            elif self._chunked_noise:
                self._rewind_noise(i, rng)
            episode = start_episode(self._config, rng, opts)
            self._states[i] = episode.state
            self._masses[i] = episode.rider_mass
            self._references[i] = episode.reference
            self._schedules[i] = episode.push_schedule
            self._k[i] = 0
            self._mass_stepped[i] = False
            self._ref_filled[i] = 0
            self._fill_reference_row(i, 1)
            if self.actuation_delay:
                self._delay[i] = 0.0
            if z is not None:
                if self._chunked_noise:
                    self._refill_noise(i, rng)
                    z[j] = self._noise[i, 0]
                    self._noise_pos[i] = 1
                else:
                    z[j] = rng.normal(0.0, 1.0, size=self._meas_dim)
        return z

    def _refill_noise(self, i: int, rng: np.random.Generator) -> None:
        self._noise_saved[i] = dict(rng.bit_generator.state)
        self._noise[i] = rng.normal(0.0, 1.0, size=(NOISE_CHUNK, self._meas_dim))
        self._noise_pos[i] = 0

    def _rewind_noise(self, i: int, rng: np.random.Generator) -> None:
        """Put row ``i``'s generator back to just after the noise it has used (undo the look-ahead)."""
        saved = self._noise_saved[i]
        if saved is None:
            return
        rng.bit_generator.state = saved
        used = int(self._noise_pos[i])
        if used:
            rng.normal(0.0, 1.0, size=(used, self._meas_dim))
        self._noise_saved[i] = None

    def _step_noise(self, rows: NDArray[np.int64]) -> FloatArray | None:
        if not self._noisy:
            return None
        if self._chunked_noise:
            pos = self._noise_pos[rows]
            for i in rows[pos >= NOISE_CHUNK].tolist():
                self._refill_noise(i, cast(np.random.Generator, self._rngs[i]))  # set by reset
            pos = self._noise_pos[rows]
            z: FloatArray = self._noise[rows, pos]
            self._noise_pos[rows] = pos + 1
            return z
        out = np.empty((len(rows), self._meas_dim))
        for j, i in enumerate(rows.tolist()):
            rng = cast(np.random.Generator, self._rngs[i])  # set by reset
            out[j] = rng.normal(0.0, 1.0, size=self._meas_dim)
        return out

    def _observe(
        self,
        rows: NDArray[np.int64],
        z: FloatArray | None,
        r: FloatArray | None = None,
        rd: FloatArray | None = None,
    ) -> ObsArray:
        """Observations of ``rows``: measured state (+ noise ``z``) and the reference ``r, ṙ`` (step 0 if None)."""
        s = self._states if len(rows) == self.num_envs else self._states[rows]
        meas = s if self.observe == "state" else s[:, [0, 2]]
        if z is not None:
            meas = meas + z * self.sensor_noise_std
        if r is None or rd is None:
            r, rd = self._ref_r[rows, 0], self._ref_rd[rows, 0]
        # float64 -> float32 on assignment rounds exactly as the single env's np.array(..., float32)
        obs = np.empty((len(rows), self._meas_dim + 2), dtype=np.float32)
        obs[:, : self._meas_dim] = meas
        obs[:, self._meas_dim] = r
        obs[:, self._meas_dim + 1] = rd
        np.maximum(obs, -self._obs_high, out=obs)
        np.minimum(obs, self._obs_high, out=obs)
        return obs

    def _pushes(self, active: BoolArray, t0: FloatArray) -> FloatArray:
        if self.pushes is None:
            return np.zeros(self.num_envs)
        if not self._random_pushes:
            return np.where(active, cast(FloatArray, self._push_table)[self._k], 0.0)
        out = np.zeros(self.num_envs)
        for i in np.flatnonzero(active).tolist():
            schedule = cast(PushSchedule, self._schedules[i])  # set by reset
            out[i] = schedule.force(float(t0[i]))
        return out

    def _update_push_table(self) -> None:
        if self.pushes is not None and not isinstance(self.pushes, RandomPushes):
            self._push_table = fixed_push_table(self.pushes, self._times)

    def _fill_reference_row(self, i: int, needed: int) -> None:
        start = int(self._ref_filled[i])
        stop = next_fill(start, needed, len(self._times))
        reference = cast(Reference, self._references[i])  # set by reset
        r, rd = evaluate_reference(reference, self._times[start:stop])
        self._ref_r[i, start:stop] = r
        self._ref_rd[i, start:stop] = rd
        self._ref_filled[i] = stop

    def _ensure_reference(self, needed: NDArray[np.int64]) -> None:
        short = np.flatnonzero(needed >= self._ref_filled)
        for i in short.tolist():
            self._fill_reference_row(i, int(needed[i]))

    def _grow(self, needed: int) -> None:
        """Double the time grid (and the per-row tables) until step index ``needed`` fits (no TimeLimit)."""
        steps = len(self._times) - 1
        while steps < needed:
            steps *= 2
        extra = steps + 1 - len(self._times)
        self._times = shared_time_grid(self.dt, steps)
        self._ref_r = np.concatenate([self._ref_r, np.zeros((self.num_envs, extra))], axis=1)
        self._ref_rd = np.concatenate([self._ref_rd, np.zeros((self.num_envs, extra))], axis=1)
        self._row_offsets = self._rows * len(self._times)
        self._update_push_table()

    def _info_rows(
        self,
        rows: NDArray[np.int64],
        k: NDArray[np.int64],
        r: FloatArray,
        rd: FloatArray,
        force: FloatArray,
        push: FloatArray,
        cost: dict[str, FloatArray],
    ) -> dict[str, Any]:
        """Vector ``info`` (Gymnasium's layout: full-length arrays and ``_key`` masks) for ``rows``."""
        n = self.num_envs
        everyone = len(rows) == n and bool(np.array_equal(rows, self._rows))
        states = self._states if everyone else self._states[rows]
        masses = self._masses if everyone else self._masses[rows]

        def spread(values: Any, shape: tuple[int, ...] = ()) -> Any:
            if everyone:
                return np.array(values, dtype=np.float64)
            out = np.zeros((n, *shape))
            out[rows] = values
            return out

        if everyone:
            mask = np.ones(n, dtype=np.bool_)
        else:
            mask = np.zeros(n, dtype=np.bool_)
            mask[rows] = True
        cost_info: dict[str, Any] = {}
        for key in _COST_KEYS:
            cost_info[key] = spread(np.broadcast_to(cost[key], (len(rows),)))
            cost_info[f"_{key}"] = mask.copy()
        return {
            "time": spread(self._times[k]),
            "_time": mask.copy(),
            "rider_mass": spread(masses),
            "_rider_mass": mask.copy(),
            "reference": spread(r),
            "_reference": mask.copy(),
            "reference_rate": spread(rd),
            "_reference_rate": mask.copy(),
            "state": spread(states, (4,)),
            "_state": mask.copy(),
            "force": spread(force),
            "_force": mask.copy(),
            "push": spread(push),
            "_push": mask.copy(),
            "cost": cost_info,
            "_cost": mask,
        }

    def _add_final(self, info: dict[str, Any], final: dict[str, Any]) -> None:
        """``final_obs`` / ``final_info`` of the rows done this step (Gymnasium's SAME_STEP layout)."""
        n = self.num_envs
        rows = final["rows"]
        mask = np.zeros(n, dtype=np.bool_)
        mask[rows] = True
        final_obs = np.full(n, None, dtype=object)
        for j, i in enumerate(rows.tolist()):
            final_obs[i] = final["obs"][j]
        info["final_obs"] = final_obs
        info["_final_obs"] = mask
        info["final_info"] = final["info"]
        info["_final_info"] = mask.copy()
