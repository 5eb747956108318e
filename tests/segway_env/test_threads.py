"""KernelThreads: the serial/parallel choice of the vector env's step, on fake kernels and a fake clock."""

from __future__ import annotations

import numba
import pytest

from segway_env import threads as th
from segway_env.threads import PARALLEL_ROWS, KernelThreads


class _Clock:
    """A clock that each fake kernel advances by its own cost."""

    def __init__(self) -> None:
        self.now = 0.0
        self.calls: list[str] = []

    def __call__(self) -> float:
        return self.now

    def kernel(self, name: str, cost: dict[str, float]) -> th.Kernel:
        def run() -> None:
            self.calls.append(name)
            self.now += cost[name]

        return run


needs_two = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")


@needs_two
def test_auto_runs_the_faster_kernel_and_follows_a_change_of_load() -> None:
    """Parallel faster: it runs parallel; then it gets 8x slower (busy cores): serial within one probe, and back."""
    clock = _Clock()
    cost = {"serial": 1.0, "parallel": 0.5}
    serial, parallel = clock.kernel("serial", cost), clock.kernel("parallel", cost)
    chooser = KernelThreads("auto", PARALLEL_ROWS, clock=clock)
    for _ in range(20):
        chooser.run(serial, parallel)
    assert chooser.parallel and clock.calls[-10:] == ["parallel"] * 10
    cost["parallel"] = 8.0  # the machine got busy
    clock.calls.clear()
    for _ in range(200):
        chooser.run(serial, parallel)
    assert not chooser.parallel
    assert clock.calls.count("parallel") <= 1 + 200 // th.PROBE_CALLS  # one slow call, then probes that back off
    clock.calls.clear()
    for _ in range(20 * th.MAX_PROBE_CALLS):
        chooser.run(serial, parallel)
    assert clock.calls.count("parallel") <= 20 + 7  # the interval grew to MAX_PROBE_CALLS within a few probes
    cost["parallel"] = 0.5  # idle again
    for _ in range(th.MAX_PROBE_CALLS + th.PROBE_TIMINGS + 1):  # within one interval and one probe
        chooser.run(serial, parallel)
    assert chooser.parallel


class _Pattern:
    """A clock whose kernels cost, call after call, the next value of their own cycle of costs."""

    def __init__(self, costs: dict[str, list[float]]) -> None:
        self.now = 0.0
        self.costs = costs
        self.calls = {name: 0 for name in costs}

    def __call__(self) -> float:
        return self.now

    def kernel(self, name: str) -> th.Kernel:
        def run() -> None:
            cycle = self.costs[name]
            self.now += cycle[self.calls[name] % len(cycle)]
            self.calls[name] += 1

        return run


def _auto_time(costs: dict[str, list[float]], calls: int) -> tuple[float, int]:
    """Total time of ``calls`` steps under ``"auto"`` on kernels of these cost cycles, and the parallel calls."""
    clock = _Pattern(costs)
    chooser = KernelThreads("auto", PARALLEL_ROWS, clock=clock)
    serial, parallel = clock.kernel("serial"), clock.kernel("parallel")
    for _ in range(calls):
        chooser.run(serial, parallel)
    return clock.now, clock.calls["parallel"]


@needs_two
def test_lucky_parallel_calls_on_busy_cores_do_not_win() -> None:
    """Busy cores: most parallel calls wait on descheduled workers (10x), some are lucky (0.3x). The median of a
    probe would pick parallel; the time per call keeps serial, and the probes cost little."""
    calls = 4000
    total, used = _auto_time({"serial": [1.0], "parallel": [0.3, 0.3, 10.0, 0.3, 10.0, 10.0]}, calls)
    assert total <= 1.05 * calls * 1.0
    assert used <= 4 * 12  # a few probes of at most PROBE_TIMINGS calls each


@needs_two
def test_one_preempted_serial_call_does_not_hand_the_step_to_a_slower_parallel_loop() -> None:
    """A serial call preempted now and then (30x) must not make a parallel loop that is 3x slower look faster."""
    calls = 4000
    serial = [1.0] * 49 + [30.0]
    total, _ = _auto_time({"serial": serial, "parallel": [3.0]}, calls)
    assert total <= 1.05 * calls * sum(serial) / len(serial)


@needs_two
def test_idle_cores_keep_the_parallel_loop_despite_a_preempted_call() -> None:
    """Idle: parallel 0.55x, both modes preempted once in a while: auto stays within 5 % of parallel alone."""
    calls = 4000
    parallel = [0.55] * 99 + [20.0]
    total, used = _auto_time({"serial": [1.0] * 63 + [20.0], "parallel": parallel}, calls)
    assert total <= 1.05 * calls * sum(parallel) / len(parallel)
    assert used >= 0.95 * calls


def test_fixed_settings_and_small_envs_never_time_anything() -> None:
    clock = _Clock()
    cost = {"serial": 1.0, "parallel": 0.1}
    serial, parallel = clock.kernel("serial", cost), clock.kernel("parallel", cost)
    for chooser in (KernelThreads(1, 4096, clock=clock), KernelThreads("auto", PARALLEL_ROWS - 1, clock=clock)):
        for _ in range(50):
            chooser.run(serial, parallel)
        assert not chooser.parallel
    assert set(clock.calls) == {"serial"}
    if numba.config.NUMBA_NUM_THREADS >= 2:
        clock.calls.clear()
        fixed = KernelThreads(2, 4096, clock=clock)
        fixed.run(serial, parallel)
        assert fixed.parallel and clock.calls == ["parallel"]


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "fast", 10_000])
def test_bad_threads_are_rejected(bad: object) -> None:
    with pytest.raises(ValueError, match=r"threads must be 'auto' or an integer in \[1, "):
        KernelThreads(bad, 8)


@needs_two
def test_a_costly_probe_is_not_repeated_before_it_is_paid_for() -> None:
    """A fresh env on busy cores: the first parallel probe costs 12 serial calls; the next one waits until that
    extra time is PROBE_SHARE of the step time, so 1000 steps cost at most 2 % more than serial alone."""
    calls = 1000
    total, used = _auto_time({"serial": [1.0], "parallel": [12.0]}, calls)
    assert used == 1
    assert total <= (1.0 + 2 * th.PROBE_SHARE) * calls
