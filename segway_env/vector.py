"""``SegwayVectorEnv``: a native, batched :class:`gymnasium.vector.VectorEnv` of the Segway with a rider.

(Over 400 lines: one Gymnasium class, whose reset and autoreset rules and their docs belong together.)

The ``vector_entry_point`` of ``Segway-v0`` and ``SegwayMeasured-v0``:
``gym.make_vec("Segway-v0", num_envs=1024)`` builds it. Every row is stepped by the compiled
:func:`segway_env.kernel_rows.step_rows`, a parallel loop of the very :func:`~segway_env.kernel.period`
the single env calls (RK4 of :func:`segway_env.dynamics._accelerations`, cost, fall test), with
the action clip, the delay line, the next reference and the float32 observation; nothing of the
model is copied here.

Reproducibility and equivalence with the single env
---------------------------------------------------
The vector env owns **one** generator (``reset(seed=s)`` seeds it as ``gym.make(id).reset(seed=s)``
seeds the single env's ``np_random``). Episode starts are drawn in batches from it
(:func:`segway_env.episode.draw_starts`: initial states, rider masses, random references, push
schedules of every row being reset, in that order), then the observation noise of the stepping
rows, one ``(rows, d)`` draw per step. So:

- a run is reproducible from its seed (and its actions);
- with ``num_envs=1`` it is ``gym.make(id)`` seeded ``s`` bit for bit (observations, rewards,
  terminations, ``info``), across falls, truncations and autoresets;
- every row of any size follows the single env's step bit for bit from the same start: started
  with the row's initial state, rider mass and reference as ``reset`` options and fed the row's
  actions, a single env reproduces the row exactly (without noise, which the two draw from
  different streams).

Gymnasium's per-env seeds, ``reset(seed=[s0, s1, ...])`` (and ``reset_rows`` with seeds, which
the evaluator uses), give a row a generator of its own: that row is then the single env reset
with its seed, bit for bit, noise and random pushes included, at the price of per-row draws.
``tests/segway_env/test_vector.py`` checks all four. (Until the kernel, row ``i`` replayed the
single env seeded ``seed + i``; that needed one generator per row, drawn in Python at every
autoreset, which made episode starts the cost of the whole step.)

Speed
-----
One compiled call per step (:func:`segway_env.kernel_rows.step_rows`) does the physics, the
reward and the flags, the observations and the ``info`` columns of all rows (``info`` entries are
views of one fresh block per step), lists the rows that are done (the next step's starts), and
installs the rows that start an episode, each in its chunk of rows: with the
shared generator, a plain reset and the random reference, their starts are one
``Generator.random`` block (``draw_starts``' numbers, in its order) turned into states, masses
and references inside the kernel. Other starts (own generators, options, other references,
:class:`~segway_env.RandomPushes`, a mass step, a row starting alone) go through
:func:`segway_env.episode.draw_starts` and :func:`~segway_env.kernel_rows.install_rows`.
References other than the random mixture are evaluated once per distinct reference on the time
grid (:class:`~segway_env.episode.ReferenceTables`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, cast

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from segway_env import kernel_rows
from segway_env.config import ConfigView, EnvConfig
from segway_env.disturbances import PushSchedule, RandomPushes
from segway_env.episode import ReferenceTables, Starts, check_options, draw_starts, fixed_push_table
from segway_env.layout import ROW_INFO, constants, start_constants
from segway_env.references import mixture_columns
from segway_env.threads import KernelThreads
from segway_env.vector_info import add_final, vector_info

__all__ = ["SegwayVectorEnv"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
ObsArray = NDArray[np.float32]

#: Steps of the time grid when there is no ``max_episode_steps``; it doubles on demand.
_GRID_STEPS = 1024


def _count_or_none(name: str, value: object) -> int | None:
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1 or None (no truncation), got {value!r}")
    return int(value)


class SegwayVectorEnv(ConfigView, VectorEnv[ObsArray, NDArray[np.float32], NDArray[Any]]):
    """``num_envs`` Segway-with-rider environments stepped as one batch (next-step autoreset).

    Each row is :class:`segway_env.SegwayEnv` with the same configuration (spaces, reward,
    references, rider-mass randomisation, pushes, mass step, noise, delay and saturation)
    followed by a ``TimeLimit`` of ``max_episode_steps``.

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
    render_mode : {"rgb_array"} or None
        ``render()`` returns a tuple of one RGB frame per row (as ``SyncVectorEnv`` does).
    threads : "auto" or int
        numba threads of the step (:mod:`segway_env.threads`): ``"auto"`` (default) times the
        serial and the parallel kernel and runs the faster, so a loaded machine gets the serial
        loop; ``1`` always serial; ``k >= 2`` always parallel on ``k`` threads. The numbers are the
        same bits whichever runs.
    config : EnvConfig, optional
        The whole configuration; the keywords below replace its fields.
    **keywords
        The fields of :class:`segway_env.config.EnvConfig` (``params``, ``rider_mass_range``,
        ``observe``, ``reference``, ``dt``, ...), as :class:`segway_env.SegwayEnv` takes them.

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

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012 - Gymnasium API

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = 1000,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        threads: int | str = "auto",
        config: EnvConfig | None = None,
        **keywords: Any,
    ) -> None:
        if isinstance(num_envs, (bool, np.bool_)) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.max_episode_steps = _count_or_none("max_episode_steps", max_episode_steps)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(
                f"autoreset_mode must be AutoresetMode.NEXT_STEP or AutoresetMode.SAME_STEP, got {autoreset_mode!r}"
            )
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"render_mode must be None or 'rgb_array' for SegwayVectorEnv (one frame per row), got "
                f'{render_mode!r}; to watch an episode use gym.make("Segway-v0", render_mode="human")'
            )
        self.config = EnvConfig.build("SegwayVectorEnv", config, keywords)
        kernel_rows.warm_up()
        n = self.num_envs = int(num_envs)
        self._threads = KernelThreads(threads, n)
        self.autoreset_mode = mode
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "autoreset_mode": mode, "render_fps": max(1, round(1.0 / self.dt))}
        self._obs_high = self.config.obs_high
        self.single_observation_space = spaces.Box(-self._obs_high, self._obs_high, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self._meas_dim = 4 if self.observe == "state" else 2
        self._noisy = bool(np.any(self.sensor_noise_std))
        self._c = constants(self.config)
        p = self.params

        steps = self.max_episode_steps if self.max_episode_steps is not None else _GRID_STEPS
        self._tables = ReferenceTables(self.dt, steps, 2 * self.track_limit)
        self._push_table = self._fixed_pushes()
        self._rng: np.random.Generator | None = None  # the shared generator
        self._own: list[np.random.Generator | None] = [None] * n  # rows reset with a seed of their own
        self._owned = np.zeros(n, dtype=np.bool_)  # which rows have one
        self._states = np.zeros((4, n))  # column-wise: row i's state is self._states[:, i]
        self._k = np.zeros(n, dtype=np.int64)
        self._masses = np.full(n, p.m)
        self._mass_stepped = np.zeros(n, dtype=np.bool_)
        self._schedules: list[PushSchedule | None] = [None] * n
        # Each row's current push force (N) and the time until which it holds (PushSchedule.valid_until).
        self._push_force = np.zeros(n)
        self._push_until = np.full(n, -np.inf)
        self._ref_index = np.full(n, -1, dtype=np.int64)
        self._d = start_constants(self.config)
        # Episode starts drawn as one block of uniform numbers and installed by the step kernel (module docstring).
        ref = self.config.reference
        self._uniform_starts = (
            isinstance(ref, str)
            and ref == "random"
            and self.mass_step is None
            and not isinstance(self.pushes, RandomPushes)
        )
        cols = mixture_columns(self.horizon)
        self._uniform_per_row = (
            4 + (self.config.mass_range is not None) + 5 * cols
        )  # numbers per start: state, mass, mixture
        self._mixtures = np.zeros((n, 4, cols))
        self._counts = np.ones(n, dtype=np.int64)
        self._r_now = np.zeros(n)
        self._rd_now = np.zeros(n)
        self._delay = np.zeros((n, self.actuation_delay))
        self._delay_pos = 0
        self._no_noise = np.zeros((n, self._meas_dim))
        self._obs = np.zeros((n, self._meas_dim + 2), dtype=np.float32)
        self._autoreset = np.zeros(n, dtype=np.bool_)
        # The rows the next step starts (``np.flatnonzero(self._autoreset)``, listed by the step kernel); None:
        # from the mask. Two buffers, one per step in turn, so a step never writes the list it reads.
        self._starting: NDArray[np.int64] | None = None
        self._done_rows = (np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64))
        self._steps = 0
        self._actions = np.empty(n)  # the step's actions as float64
        self._max_steps = self.max_episode_steps if self.max_episode_steps is not None else np.iinfo(np.int64).max
        self._no_push = np.zeros(n)
        self._no_rows = np.zeros(0, dtype=np.int64)
        self._no_u = np.zeros(0)
        self._rows = np.arange(n)
        self._all = np.ones(n, dtype=np.bool_)
        self._all.setflags(write=False)  # the shared "_key" mask of info entries every row reports
        self._started = False
        self._renderer: Any = None

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsArray, dict[str, Any]]:
        """Reset the sub-environments.

        ``seed``: None (carry on with the generators, or fresh entropy the first time), an int
        (seeds the shared generator as the single env's ``reset(seed=...)`` does; every row draws
        from it) or a sequence of ``num_envs`` ints or Nones (Gymnasium's per-env seeds: row ``i``
        then owns a generator seeded ``seed[i]`` and is the single env reset with that seed, bit for
        bit, at the price of per-row draws). ``options`` are those of
        :meth:`segway_env.SegwayEnv.reset`, applied to every reset row, plus ``reset_mask`` (bool
        array ``(num_envs,)``) to reset only some rows.
        """
        n = self.num_envs
        seeds: list[int | None] = [None] * n
        if isinstance(seed, Sequence):
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(
                    f"seed must be None, an int or a sequence of num_envs={n} ints or Nones, got length {len(seeds)}"
                )
        else:
            self._seed(seed)
            if seed is not None:
                self._disown()
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            rows = self._rows
        else:
            if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (n,)):
                raise ValueError(
                    f"options['reset_mask'] must be a numpy bool array of shape ({n},), got {mask!r}; "
                    "e.g. np.array([True, False, ...])"
                )
            rows = np.flatnonzero(mask)
            if len(rows) == 0:
                raise ValueError("options['reset_mask'] must select at least one row")
        return self.reset_rows(rows, [seeds[i] for i in rows], [options or None] * len(rows))

    def reset_rows(
        self,
        rows: NDArray[np.int64],
        seeds: Sequence[int | None],
        options: Sequence[Mapping[str, Any] | None],
    ) -> tuple[ObsArray, dict[str, Any]]:
        """Reset ``rows`` with one seed and one options mapping per row (what SB3 and the evaluator need).

        A row given an int seed owns a generator seeded with it from then on (the single env reset
        with that seed, bit for bit); a row given None keeps its own generator if it has one, else
        draws from the shared one. Returns the observations of every row and the ``info`` of the
        reset rows (masks elsewhere False).
        """
        rows = np.asarray(rows, dtype=np.int64)
        if rows.ndim != 1 or len(rows) == 0 or rows.min() < 0 or rows.max() >= self.num_envs:
            raise ValueError(f"rows must be a non-empty 1-D array of row indices in [0, {self.num_envs}), got {rows!r}")
        if len(seeds) != len(rows) or len(options) != len(rows):
            raise ValueError(
                f"reset_rows needs one seed and one options entry per row, got {len(rows)} rows, "
                f"{len(seeds)} seeds and {len(options)} options"
            )
        for seed in seeds:
            if seed is not None and (isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer))):
                raise TypeError(f"each seed must be an int or None, got {seed!r}")
        if len(np.unique(rows)) != len(rows):
            raise ValueError(f"rows must not repeat a row, got {rows.tolist()}")
        if not self._started and len(rows) != self.num_envs:
            raise ValueError("the first reset must reset every row; call reset() without reset_mask first")
        parsed = [check_options(self.config, o) for o in options]
        if self._rng is None:
            self._seed(None)
        for i, seed in zip(rows.tolist(), seeds, strict=True):
            if seed is not None:
                self._own[i], _ = seeding.np_random(int(seed))
                self._owned[i] = True
        out, state_out = np.zeros((len(ROW_INFO), self.num_envs)), np.zeros((self.num_envs, 4))
        self._start(rows, parsed, out, state_out)
        self._started = True
        self._autoreset[rows] = False
        self._starting = None  # the rows to start at the next step: from the mask
        return self._obs.copy(), self._info(rows, out, state_out)

    def step(self, actions: NDArray[np.float32]) -> tuple[ObsArray, FloatArray, BoolArray, BoolArray, dict[str, Any]]:
        """Step every row with ``actions`` of shape ``(num_envs, 1)`` (normalised forces, clipped to ±1)."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        a = np.asarray(actions)
        if a.shape not in ((n, 1), (n,)) or a.dtype.kind not in "iuf":
            raise ValueError(
                f"actions must be a real array of shape ({n}, 1), got shape {a.shape} and dtype {a.dtype}; "
                f"pass e.g. np.zeros(({n}, 1), dtype=np.float32)"
            )
        flat = a.reshape(n)
        if flat.dtype != np.float32 and flat.dtype != np.float64:
            flat = flat.astype(np.float64)
        a64 = self._actions
        if kernel_rows.load_actions(flat, a64):  # before anything draws or changes
            bad = np.flatnonzero(~np.isfinite(a64))
            raise ValueError(f"actions must be finite, got non-finite values in rows {bad[:10].tolist()}")
        resetting = self._autoreset
        rows = np.flatnonzero(resetting) if self._starting is None else self._starting
        active = ~resetting if len(rows) else self._all
        if self.max_episode_steps is None and int(self._k.max()) + 1 >= len(self._tables.times):
            self._grow(int(self._k.max()) + 1)
        if self.mass_step is not None:
            t0 = self._tables.times[self._k]
            steps_now = active & ~self._mass_stepped & (t0 >= self.mass_step.time - 1e-12)
            if steps_now.any():
                self._mass_stepped |= steps_now
                self._masses[steps_now] += self.mass_step.delta
        push = self._pushes(active)
        z = self._step_noise(active, len(rows) > 0)
        # Rows done at the last step start now; drawn here (after the step's noise, the order of the
        # draws) and installed by the step kernel when one block of uniform numbers serves them.
        fused = self._uniform(rows)
        u, reset_noise = self._draw_uniform(len(rows)) if fused else (self._no_u, self._no_noise)
        out, state_out = np.empty((len(ROW_INFO), n)), np.empty((n, 4))
        reward, flags, done = np.empty(n), np.empty((2, n), dtype=np.bool_), np.empty(n, dtype=np.bool_)
        terminated, truncated = flags
        tables = self._tables
        done_rows = self._done_rows[self._steps % 2]  # not the buffer ``rows`` may be a view of
        self._steps += 1
        count = self._threads.run(
            kernel_rows.step_rows_serial, kernel_rows.step_rows,
            a64, active, self._states, self._masses, push, self._k, self._r_now, self._rd_now, self._delay,
            self._delay_pos, tables.times, self._ref_index, tables.r, tables.rd, self._mixtures, self._counts, z,
            self.config.noise_std, self._obs_high, self._c, self._max_steps, out, self._obs, state_out, reward,
            terminated, truncated, done, rows if fused else self._no_rows, u, self._d, reset_noise,
            self._mass_stepped, done_rows,
        )  # fmt: skip
        self._starting = done_rows[:count]
        if self.actuation_delay:
            self._delay_pos = (self._delay_pos + 1) % self.actuation_delay
        if len(rows) and not fused:
            self._start(rows, [{}] * len(rows), out, state_out)
        self._autoreset = done
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            d = np.flatnonzero(done)
            every = len(d) == n  # then info holds views of the arrays the install below rewrites
            final_info = self._info(d, out.copy(), state_out.copy()) if every else self._info(d, out, state_out)
            final_obs = self._obs[d].copy()
            self._start(d, [{}] * len(d), out, state_out)
            info = self._info(self._rows, out, state_out)
            add_final(info, d, final_obs, final_info, n)
            self._autoreset = np.zeros(n, dtype=np.bool_)
            self._starting = self._no_rows
        else:
            info = self._info(self._rows, out, state_out)
        return self._obs.copy(), reward, terminated, truncated, info

    def render(self) -> tuple[NDArray[np.uint8], ...] | None:
        """One RGB frame per row (``render_mode="rgb_array"``), as ``SyncVectorEnv.render`` returns them."""
        if self.render_mode is None:
            from gymnasium import logger

            logger.warn('render() called without a render_mode; pass render_mode="rgb_array" to gym.make_vec')
            return None
        if self._renderer is None:
            from segway_env.rendering import SegwayRenderer

            self._renderer = SegwayRenderer("rgb_array", self.track_limit, self.params.l, self.metadata["render_fps"])
        frames = [
            self._renderer.draw(self._states[:, i], float(self._r_now[i]), float(self._masses[i])) for i in self._rows
        ]
        return tuple(frames)

    def close_extras(self, **kwargs: Any) -> None:
        """Close the renderer, if any (no processes to release)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ read-only views
    @property
    def states(self) -> FloatArray:
        """A copy of the true states ``[x, ẋ, θ, θ̇]`` of every row, ``(num_envs, 4)`` float64."""
        return np.ascontiguousarray(self._states.T)

    @property
    def rider_masses(self) -> FloatArray:
        """The rider mass of every row's current episode, kg (after any mass step)."""
        return self._masses.copy()

    def episode_start(self, row: int) -> dict[str, Any]:
        """``reset`` options that start a single env on row ``row``'s current episode (state at k = 0 only)."""
        from segway_env.references import MixtureReference

        if self._ref_index[row] >= 0:
            reference: Any = self._tables.reference(int(self._ref_index[row]))
        else:
            reference = MixtureReference.from_array(self._mixtures[row], int(self._counts[row]))
        return {"rider_mass": float(self._masses[row]), "reference": reference}

    # ------------------------------------------------------------------ internals
    def seed_generator(self, seed: int) -> None:
        """Seed the shared generator as ``reset(seed=...)`` does, without resetting (the next reset draws from it)."""
        if seed is None:
            raise TypeError("seed_generator needs an int, got None")
        self._seed(seed)
        self._disown()

    def _disown(self) -> None:
        """Every row draws from the shared generator again."""
        self._own = [None] * self.num_envs
        self._owned[:] = False

    def _seed(self, seed: int | None) -> None:
        if seed is None:
            if self._rng is None:
                self._rng, _ = seeding.np_random(None)
            return
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            self._rng, _ = seeding.np_random(int(seed))
        else:
            raise TypeError(f"seed must be None, an int or a sequence of num_envs ints or Nones, got {seed!r}")

    def _generator(self) -> np.random.Generator:
        if self._rng is None:  # pragma: no cover - set by reset
            raise RuntimeError("call reset() before step()")
        return self._rng

    def _uniform(self, rows: NDArray[np.int64]) -> bool:
        """Whether ``rows`` start from one block of uniform numbers of the shared generator (``kernel_rows``)."""
        return self._uniform_starts and len(rows) > 1 and not (self._owned.any() and self._owned[rows].any())

    def _draw_uniform(self, m: int) -> tuple[FloatArray, FloatArray]:
        """The uniform numbers of ``m`` plain episode starts, then their reset noise (shared generator)."""
        rng = self._generator()
        u = rng.random(m * self._uniform_per_row)
        noise = rng.normal(0.0, 1.0, size=(m, self._meas_dim)) if self._noisy else self._no_noise
        return u, noise

    def _start(
        self, rows: NDArray[np.int64], options: list[dict[str, Any]], out: FloatArray, state_out: FloatArray
    ) -> None:
        """Draw and install new episodes on ``rows``: state, reference, reset observation, cost terms and
        ``info`` columns in ``out`` and ``state_out``.

        Rows of the shared generator draw in one batch (starts, then their reset noise); a row with
        its own generator draws alone, as the single env does (its start, then its reset noise).
        """
        tables = self._tables
        if not any(options) and self._uniform(rows):
            u, noise = self._draw_uniform(len(rows))
            kernel_rows.install_uniform(
                rows, u, self._d, self._states, self._masses, self._k, self._mass_stepped, self._delay, self._mixtures,
                self._counts, self._ref_index, tables.times, tables.r, tables.rd, self._r_now, self._rd_now, noise,
                self.config.noise_std, self._obs_high, self._obs, self._c, out, state_out,
            )  # fmt: skip
            return
        owned = self._owned[rows]
        shared = np.flatnonzero(~owned) if owned.any() else None  # None: every row draws from the shared one
        if shared is None or len(shared):
            rng = self._generator()
            sub = rows if shared is None else rows[shared]
            picked = options if shared is None else [options[j] for j in shared.tolist()]
            self._install(sub, draw_starts(self.config, rng, picked), rng, out, state_out)
        if shared is not None:
            for j, i in enumerate(rows.tolist()):
                own = self._own[i]
                if own is not None:
                    self._install(rows[j : j + 1], draw_starts(self.config, own, [options[j]]), own, out, state_out)

    def _install(
        self, rows: NDArray[np.int64], start: Starts, rng: np.random.Generator, out: FloatArray, state_out: FloatArray
    ) -> None:
        """Install ``start`` on ``rows`` (then draw their reset noise from ``rng``), in one compiled call."""
        width = start.mixtures.shape[2]
        if width > self._mixtures.shape[2]:
            grown = np.zeros((self.num_envs, 4, width))
            grown[:, :, : self._mixtures.shape[2]] = self._mixtures
            self._mixtures = grown
        first = start.references[0]
        if first is None and start.references.count(None) == len(rows):  # every row has its mixture
            index = np.full(len(rows), -1, dtype=np.int64)
        elif all(ref is first for ref in start.references):  # one reference for every row
            index = np.full(len(rows), self._tables.index(first), dtype=np.int64)  # type: ignore[arg-type]
        else:
            index = np.array([-1 if ref is None else self._tables.index(ref) for ref in start.references])
        if isinstance(self.pushes, RandomPushes):
            for j, i in enumerate(rows.tolist()):
                self._schedules[i] = start.schedules[j]
            self._push_force[rows] = 0.0
            self._push_until[rows] = -np.inf
        noise = rng.normal(0.0, 1.0, size=(len(rows), self._meas_dim)) if self._noisy else self._no_noise
        tables = self._tables
        kernel_rows.install_rows(
            rows, start.states, start.masses, start.mixtures, np.maximum(start.counts, 1), index, self._states,
            self._masses, self._k, self._mass_stepped, self._delay, self._mixtures, self._counts, self._ref_index,
            tables.times, tables.r, tables.rd, self._r_now, self._rd_now, noise, self.config.noise_std,
            self._obs_high, self._obs, self._c, out, state_out,
        )  # fmt: skip
        if len(self._tables) > 4 * self.num_envs + 64:  # references passed per reset pile up
            self._ref_index = self._tables.compact(self._ref_index)

    def _step_noise(self, active: BoolArray, any_reset: bool) -> FloatArray:
        """The observation noise of the stepping rows (shared generator in one draw, own ones row by row)."""
        if not self._noisy:
            return self._no_noise
        n, d = self.num_envs, self._meas_dim
        owned = self._owned if self._owned.any() else None
        if owned is None and not any_reset:
            return self._generator().normal(0.0, 1.0, size=(n, d))
        z = np.zeros((n, d))
        shared = active if owned is None else active & ~owned
        if shared.any():
            z[shared] = self._generator().normal(0.0, 1.0, size=(int(shared.sum()), d))
        if owned is not None:
            for i in np.flatnonzero(active & owned).tolist():  # standard_normal: normal(0, 1)'s numbers, faster
                cast(np.random.Generator, self._own[i]).standard_normal(out=z[i])
        return z

    def _pushes(self, active: BoolArray) -> FloatArray:
        if self.pushes is None:
            return self._no_push
        if self._push_table is not None:
            return np.where(active, self._push_table[self._k], 0.0)
        t0 = self._tables.times[self._k]
        # Only rows at a push's start or end ask their schedule: between those times the force holds.
        for i in np.flatnonzero(active & (t0 >= self._push_until)).tolist():
            schedule = self._schedules[i]
            if schedule is not None:
                self._push_force[i] = schedule.force(float(t0[i]))
                self._push_until[i] = schedule.valid_until
        return np.where(active, self._push_force, 0.0)

    def _fixed_pushes(self) -> FloatArray | None:
        if self.pushes is None or isinstance(self.pushes, RandomPushes):
            return None
        return fixed_push_table(self.pushes, self._tables.times)

    def _grow(self, needed: int) -> None:
        """Double the time grid (and the reference tables) until step index ``needed`` fits (no TimeLimit)."""
        steps = len(self._tables.times) - 1
        while steps < needed:
            steps *= 2
        self._tables.grow(steps)
        self._push_table = self._fixed_pushes()

    def _info(self, rows: NDArray[np.int64], out: FloatArray, state_out: FloatArray) -> dict[str, Any]:
        """Vector ``info`` of ``rows`` from this step's block ``out`` (:data:`~segway_env.layout.ROW_INFO`) and
        states ``state_out``, both fresh arrays: every row's entries are views of them."""
        return vector_info(rows, self.num_envs, self._all, out, state_out)
