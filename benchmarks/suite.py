"""The in-process measurements: single-env step time, vector-env throughput, resets, throughput under load.

(Over 400 lines: four measurements of the same envs, interleaved the same way; the rest of the
bench already lives in the modules below.)

Training throughput (PPO, SAC) is :mod:`benchmarks.training`; kernel compile time, the
leaderboard's wall time and the machine description are :mod:`benchmarks.external`; the shared
helpers :mod:`benchmarks.timing`.

Every function returns plain numbers; :mod:`benchmarks.report` turns them into the table.
Actions are drawn from seeded generators before the clock starts; each figure is the median of
several interleaved rounds (round ``r`` measures every contender once before round ``r + 1``
starts), which cancels most of the drift of a shared machine.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import segway_env  # noqa: F401 - registers the ids
from benchmarks.timing import check_positive_int, lqr_gain, median_of_rounds, samples_of_rounds

__all__ = [
    "LOAD_NAMES",
    "LoadResult",
    "ResetResult",
    "SingleResult",
    "VectorResult",
    "measure_resets",
    "measure_single",
    "measure_under_load",
    "measure_vector",
]

SINGLE_IDS = ("CartPole-v1", "Pendulum-v1", "Segway-v0", "SegwayMeasured-v0")


# ---------------------------------------------------------------------- single env
@dataclass(frozen=True)
class SingleResult:
    """Median time of one ``env.step`` through ``gym.make`` (wrappers included), µs, per env id.

    Also, measured in the same rounds, one ``segway_rhs`` and one ``rk4_step`` call on a single
    state (keys :data:`RHS_NAME`, :data:`RK4_NAME`): the physics inside a ``Segway-v0`` step.
    """

    step_us: dict[str, float]
    steps: int
    rounds: int


def _single_runner(env_id: str, steps: int, seed: int) -> Callable[[], float]:
    env = gym.make(env_id)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=seed)
    step, reset = env.step, env.reset

    def run() -> float:
        start = time.perf_counter()
        for action in actions:
            _, _, terminated, truncated, _ = step(action)
            if terminated or truncated:
                reset()
        return (time.perf_counter() - start) / steps * 1e6

    run()  # warm-up: first calls pay the passive checker and caches
    return run


def measure_single(steps: int = 4000, rounds: int = 5, seed: int = 0) -> SingleResult:
    """µs per step of ``CartPole-v1``, ``Pendulum-v1``, ``Segway-v0`` and ``SegwayMeasured-v0``.

    Random actions from the seeded action space; an episode that ends is reset inside the loop,
    so resets are part of the figure (a few % for every env here).
    """
    check_positive_int("steps", steps)
    check_positive_int("rounds", rounds)
    runners = {env_id: _single_runner(env_id, steps, seed) for env_id in SINGLE_IDS}
    runners.update(_physics_runners(steps))
    return SingleResult(median_of_rounds(rounds, runners), steps, rounds)


#: Names of the physics-only contenders of :func:`measure_single`.
RHS_NAME, RK4_NAME = "segway_rhs (one call)", "rk4_step (one state, numpy)"
SCALAR_NAME = "kernel.step_single (one state, compiled: the single env's whole period)"


def _physics_runners(steps: int) -> dict[str, Callable[[], float]]:
    from segway_env import SegwayParams, kernel, layout
    from segway_env.config import EnvConfig
    from segway_env.dynamics import rk4_step, segway_rhs

    params = SegwayParams()
    x = np.array([0.1, 0.0, 0.05, 0.0])
    config = EnvConfig()
    c, state, out = layout.constants(config), x.copy(), np.zeros(len(layout.OUTPUTS))
    line, z, std, obs = np.zeros(0), np.zeros(4), np.zeros(4), np.zeros(6, dtype=np.float32)

    def one_step() -> None:
        state[:] = x
        kernel.step_single(0.02, state, 0.0, 0.0, 0.0, 0.0, 0.0, 100.0, c, line, 0, z, std, config.obs_high, out, obs)

    def timed(fn: Callable[[], object]) -> Callable[[], float]:
        def run() -> float:
            start = time.perf_counter()
            for _ in range(steps):
                fn()
            return (time.perf_counter() - start) / steps * 1e6

        run()
        return run

    return {
        RHS_NAME: timed(lambda: segway_rhs(0.0, x, (10.0, 0.0), params)),
        RK4_NAME: timed(lambda: rk4_step(x, (10.0, 0.0), 0.01, params)),
        SCALAR_NAME: timed(one_step),
    }


# ---------------------------------------------------------------------- vector env
@dataclass(frozen=True)
class VectorResult:
    """Env-steps per second of each vector env at each batch size (``None``: not measured)."""

    sizes: tuple[int, ...]
    sps: dict[str, dict[int, float | None]] = field(default_factory=dict)
    rounds: int = 3
    threads: int = 1


def _steps_for(num_envs: int, env_steps: int, least: int = 10) -> int:
    return int(min(3000, max(least, env_steps // num_envs)))


def _cartpole_vector_runner(num_envs: int, steps: int, seed: int) -> Callable[[], float]:
    from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

    envs = CartPoleVectorEnv(num_envs=num_envs)
    envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = [rng.integers(0, 2, size=num_envs) for _ in range(16)]
    return _replay_runner(envs, actions, steps)


def _replay_runner(envs: Any, actions: list[np.ndarray], steps: int) -> Callable[[], float]:
    """Env-steps/s of ``steps`` batched steps cycling through ``actions``; warmed up once before timing."""
    num_envs = len(actions[0])

    def run() -> float:
        start = time.perf_counter()
        for t in range(steps):
            envs.step(actions[t % len(actions)])
        return num_envs * steps / (time.perf_counter() - start)

    run()
    return run


def _segway_vector_runner(
    num_envs: int, steps: int, seed: int, policy: str, threads: int | str = "auto"
) -> Callable[[], float]:
    envs = gym.make_vec("Segway-v0", num_envs=num_envs, threads=threads)
    obs, _ = envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = [rng.uniform(-1.0, 1.0, size=(num_envs, 1)).astype(np.float32) for _ in range(16)]
    gain = lqr_gain().astype(np.float32)
    state = {"obs": obs}

    def run() -> float:
        step = envs.step
        start = time.perf_counter()
        if policy == "random":
            for t in range(steps):
                step(actions[t % 16])
        else:
            obs = state["obs"]
            for _ in range(steps):
                err = obs[:, :4].copy()
                err[:, :2] -= obs[:, 4:6]
                obs = step(np.clip(-(err @ gain), -1.0, 1.0)[:, None])[0]
            state["obs"] = obs
        return num_envs * steps / (time.perf_counter() - start)

    run()
    return run


def _sync_vector_runner(num_envs: int, steps: int, seed: int) -> Callable[[], float]:
    envs = gym.make_vec("Segway-v0", num_envs=num_envs, vectorization_mode="sync")
    envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = [rng.uniform(-1.0, 1.0, size=(num_envs, 1)).astype(np.float32) for _ in range(16)]
    return _replay_runner(envs, actions, steps)


def _kernel_runner(num_envs: int, steps: int, seed: int) -> Callable[[], float]:
    """Row-steps/s of the compiled step alone (one thread, no env around it): the physics' share."""
    from segway_env import kernel_rows
    from segway_env.layout import ROW_INFO
    from segway_env.vector import SegwayVectorEnv

    env = SegwayVectorEnv(num_envs, reference="step")
    env.reset(seed=seed)
    t, n = env._tables, num_envs  # the env's own arrays, so the kernel sees exactly what a step gives it
    k, out, obs, state_out = env._k.copy(), np.empty((len(ROW_INFO), n)), env._obs.copy(), np.empty((n, 4))
    flags = np.empty((3, n), dtype=np.bool_)
    args = (np.zeros(n), env._all, env._states.copy(), env._masses, np.zeros(n), k, env._r_now.copy(),
            env._rd_now.copy(), env._delay, 0, t.times, env._ref_index, t.r, t.rd, env._mixtures, env._counts,
            env._no_noise, env.config.noise_std, env._obs_high, env._c, 1000, out, obs, state_out, np.empty(n),
            flags[0], flags[1], flags[2], env._no_rows, env._no_u, env._d, env._no_noise, env._mass_stepped.copy(),
            np.empty(n, dtype=np.int64))  # fmt: skip

    def run() -> float:
        start = time.perf_counter()
        for _ in range(steps):
            k[:] = 0
            kernel_rows.step_rows_serial(*args)
        return num_envs * steps / (time.perf_counter() - start)

    run()
    return run


#: The contenders of :func:`measure_vector`, in the report's column order.
VECTOR_NAMES = (
    "CartPoleVectorEnv",
    "SegwayVectorEnv (random, 1 thread)",
    "SegwayVectorEnv (LQR, 1 thread)",
    "SegwayVectorEnv (random, all threads)",
    "SegwayVectorEnv (LQR, all threads)",
    "SegwayVectorEnv (random, threads='auto')",
    "SyncVectorEnv Segway-v0",
    "step kernel alone (1 thread)",
)


def measure_vector(
    sizes: Sequence[int] = (1, 64, 1024, 4096),
    env_steps: int = 120_000,
    sync_env_steps: int = 3_000,
    rounds: int = 5,
    seed: int = 0,
) -> VectorResult:
    """Env-steps/s of ``CartPoleVectorEnv``, ``SegwayVectorEnv`` (random and LQR actions), ``SyncVectorEnv``.

    ``SegwayVectorEnv`` runs with ``threads=1``, ``threads=NUMBA_NUM_THREADS`` and the default
    ``threads="auto"`` (:mod:`segway_env.threads`); also the row-steps/s of the compiled step
    alone on the same batch (what the physics costs).

    ``env_steps`` (``sync_env_steps`` for the much slower ``SyncVectorEnv``) env-steps per round
    and contender, at least 30 batch steps; each round in a rotated order. Random actions make a Segway rider fall within about
    0.3 s, so that row has an episode start every few dozen steps per row (batched draws); the
    LQR row keeps every rider up for the whole 10 s episode.
    """
    import numba

    for name, value in (("env_steps", env_steps), ("sync_env_steps", sync_env_steps), ("rounds", rounds)):
        check_positive_int(name, value)
    sizes = tuple(check_positive_int("sizes[i]", n) for n in sizes)
    every = int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
    sps: dict[str, dict[int, float | None]] = {name: {} for name in VECTOR_NAMES}
    for n in sizes:
        steps = _steps_for(n, env_steps, least=30)
        cart, rand1, lqr1, rand_all, lqr_all, rand_auto, sync, alone = VECTOR_NAMES
        contenders = {
            cart: _cartpole_vector_runner(n, steps, seed),
            rand1: _segway_vector_runner(n, steps, seed, "random", 1),
            lqr1: _segway_vector_runner(n, steps, seed, "lqr", 1),
            rand_all: _segway_vector_runner(n, steps, seed, "random", every),
            lqr_all: _segway_vector_runner(n, steps, seed, "lqr", every),
            rand_auto: _segway_vector_runner(n, steps, seed, "random"),
            sync: _sync_vector_runner(n, _steps_for(n, sync_env_steps, least=1), seed),
            alone: _kernel_runner(n, steps, seed),
        }
        # Rotated: a forced-parallel contender's spinning OpenMP workers slow whoever runs right after it.
        for name, rate in median_of_rounds(rounds, contenders, rotate=True).items():
            sps[name][n] = rate
    return VectorResult(sizes, sps, rounds, threads=every)


# ---------------------------------------------------------------------- resets, and a busy machine
@dataclass(frozen=True)
class ResetResult:
    """Share of the step time spent starting episodes (``SegwayVectorEnv._start``), random actions."""

    num_envs: int
    steps: int
    step_ms: float
    reset_ms: float
    resets_per_step: float

    @property
    def share(self) -> float:
        """``reset_ms / step_ms``."""
        return self.reset_ms / self.step_ms


def measure_resets(num_envs: int = 4096, steps: int = 600, seed: int = 0) -> ResetResult:
    """Time ``steps`` random-action steps of ``SegwayVectorEnv`` (``threads=1``) and, within them, its episode starts.

    An episode start is Python's draw of its uniform numbers (``_draw_uniform``, timed on the
    instance) and the install that the step kernel runs after the rows' periods: the step's
    kernel call is run again on copies of its arrays, three times with the step's starting rows and
    three times with none, and the difference of the fastest of each is the install's time. Starts outside the fused path
    (``_start``, a row starting alone) are timed whole. ``step_ms`` is the median step; ``reset_ms`` the
    median over the steps with starts times their share of the steps (medians: a loaded
    machine's preemptions hit single steps and replays); rows started per step are counted from
    the ``terminated | truncated`` flags.
    """
    import inspect

    from segway_env import kernel_rows

    check_positive_int("num_envs", num_envs)
    check_positive_int("steps", steps)
    envs: Any = gym.make_vec("Segway-v0", num_envs=num_envs, threads=1).unwrapped
    envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = [rng.uniform(-1.0, 1.0, size=(num_envs, 1)).astype(np.float32) for _ in range(16)]
    rows_at = list(inspect.signature(kernel_rows._step_rows).parameters).index("rows")
    spent, calls, copied = [0.0], [], [0.0]
    start_rows, draw_uniform, run_kernel = envs._start, envs._draw_uniform, envs._threads.run

    def timed(fn: Callable[..., Any]) -> Callable[..., Any]:
        def run(*args: Any) -> Any:
            t0 = time.perf_counter()
            result = fn(*args)
            spent[0] += time.perf_counter() - t0
            return result

        return run

    def kept(serial: Callable[..., Any], parallel: Callable[..., Any], *args: Any) -> Any:
        t0 = time.perf_counter()
        calls.append([a.copy() if isinstance(a, np.ndarray) else a for a in args])  # before the call changes them
        copied[0] = time.perf_counter() - t0  # not part of the step
        return run_kernel(serial, parallel, *args)

    def replay(args: list[Any], rows: NDArray[np.int64]) -> float:
        fresh: list[Any] = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
        fresh[rows_at] = rows
        t0 = time.perf_counter()
        kernel_rows.step_rows_serial(*fresh)
        return time.perf_counter() - t0

    for t in range(50):  # into the steady state of falls and restarts
        envs.step(actions[t % 16])
    envs._start, envs._draw_uniform, envs._threads.run = timed(start_rows), timed(draw_uniform), kept
    done, step_s, start_s = 0, [], []
    for t in range(steps):
        calls.clear()
        spent[0] = 0.0
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = envs.step(actions[t % 16])
        step_s.append(time.perf_counter() - t0 - copied[0])
        done += int(np.count_nonzero(terminated | truncated))
        rows = calls[0][rows_at]
        if len(rows):
            with_rows = min(replay(calls[0], rows) for _ in range(3))  # the least preempted of three
            spent[0] += max(0.0, with_rows - min(replay(calls[0], rows[:0]) for _ in range(3)))
        start_s.append(spent[0])
    started = [x for x in start_s if x > 0.0]
    start_ms = statistics.median(started) * len(started) / steps * 1e3 if started else 0.0
    return ResetResult(num_envs, steps, statistics.median(step_s) * 1e3, start_ms, done / steps)


@dataclass(frozen=True)
class LoadResult:
    """Env-steps/s at one batch size while ``busy`` processes spin, one per core (``None``: not measured)."""

    num_envs: int
    busy: int
    load: str
    sps: dict[str, float]
    rounds: int
    #: Per contender, the lowest and highest of the rounds' ratios to CartPoleVectorEnv.
    spread: dict[str, tuple[float, float]]
    #: ``threads='auto'`` / ``threads=1``, round by round: the median and the (lowest, highest).
    auto_vs_one: tuple[float, tuple[float, float]]
    #: The same for a second ``threads=1`` env over the first: what the rounds' noise alone gives.
    control: tuple[float, tuple[float, float]]


#: The contenders of :func:`measure_under_load`.
LOAD_NAMES = ("CartPoleVectorEnv", "Segway threads='auto'", "Segway threads=1", "Segway all threads")
#: The control of :func:`measure_under_load`: a second ``threads=1`` env.
_CONTROL = "Segway threads=1, again"


def measure_under_load(num_envs: int = 4096, env_steps: int = 600_000, rounds: int = 15, seed: int = 0) -> LoadResult:
    """Random-action env-steps/s of ``CartPoleVectorEnv`` and ``SegwayVectorEnv`` while every core is busy.

    One busy-looping Python process per core (``os.cpu_count()``) runs from before the first
    round to the end (they are terminated in any case); the contenders are interleaved as in
    :func:`measure_vector`, each round in a rotated order. Ratios are also taken round by round
    (contenders of one round saw the same load): their spread, the median of ``threads='auto'``
    over ``threads=1``, and of a second, identical ``threads=1`` env over the first (the control:
    what noise alone gives). ``load`` is the load average at the end.
    """
    import numba

    check_positive_int("num_envs", num_envs)
    check_positive_int("rounds", rounds)
    steps = _steps_for(num_envs, env_steps, least=30)
    every = int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
    cart, auto, one, every_name = LOAD_NAMES
    contenders = {
        cart: _cartpole_vector_runner(num_envs, steps, seed),
        auto: _segway_vector_runner(num_envs, steps, seed, "random"),
        one: _segway_vector_runner(num_envs, steps, seed, "random", 1),
        every_name: _segway_vector_runner(num_envs, steps, seed, "random", every),
        _CONTROL: _segway_vector_runner(num_envs, steps, seed, "random", 1),
    }
    cores = os.cpu_count() or 1
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(cores)]
    try:
        time.sleep(1.0)
        for run in contenders.values():  # let "auto" see the busy machine before the clock runs
            run()
        samples = samples_of_rounds(rounds, contenders, rotate=True)
        load = "/".join(f"{v:.2f}" for v in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"
    finally:
        for proc in busy:
            proc.terminate()
        for proc in busy:
            proc.wait(timeout=10)

    def paired(a: str, b: str) -> tuple[float, tuple[float, float]]:
        ratios = [x / y for x, y in zip(samples[a], samples[b], strict=True)]
        return statistics.median(ratios), (min(ratios), max(ratios))

    sps = {name: statistics.median(samples[name]) for name in LOAD_NAMES}
    spread = {name: paired(name, cart)[1] for name in LOAD_NAMES}
    return LoadResult(num_envs, cores, load, sps, rounds, spread, paired(auto, one), paired(_CONTROL, one))
