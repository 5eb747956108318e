"""How :class:`~segway_env.vector.SegwayVectorEnv` spreads its compiled step over numba's threads.

The step kernel exists twice, compiled from one source (:mod:`segway_env.kernel`): a serial loop
on the calling thread and a ``prange`` loop on numba's threads. Both give the same bits for every
row, so the choice between them changes the speed and nothing else. :class:`KernelThreads` makes
the choice per step from the ``threads`` setting of the vector env:

- ``"auto"`` (the default): time the step, and run the faster of the two. Each mode's time per
  call is tracked; the mode not in use is timed again after a number of calls that doubles each
  time it loses (from :data:`PROBE_CALLS` up to :data:`MAX_PROBE_CALLS`), so a machine whose
  cores get busy (the parallel loop then waits on threads that other processes hold) falls back
  to the serial loop within a few calls and stays there, and a machine that becomes idle again
  gets its threads back.
- ``1``: always the serial loop (nothing runs on other threads).
- ``k >= 2``: always the parallel loop on ``k`` of numba's threads (at most
  ``numba.config.NUMBA_NUM_THREADS``, set by the environment variable ``NUMBA_NUM_THREADS``
  before numba is imported).

Below :data:`PARALLEL_ROWS` rows the serial loop always runs (a parallel region costs more than
it saves). numba's threading layer is its own choice (``NUMBA_THREADING_LAYER``: ``omp`` when
an OpenMP runtime is found, else ``tbb`` or ``workqueue``); GNU OpenMP's worker threads spin
while they wait (``OMP_WAIT_POLICY=passive`` makes them sleep), which is what makes a parallel
loop so slow on a loaded machine, and what ``"auto"`` steps around without changing any setting
of the process.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Literal

import numba

__all__ = ["MAX_PROBE_CALLS", "PARALLEL_ROWS", "PROBE_CALLS", "KernelThreads", "check_threads"]

#: Rows from which the parallel loop may run (below it a parallel region costs more than it saves).
PARALLEL_ROWS = 256
#: Calls between two timings of the mode not in use, after a switch (``threads="auto"``).
PROBE_CALLS = 32
#: The longest interval between two such timings, in calls.
MAX_PROBE_CALLS = 2048
#: Calls at the start that alternate the two modes, so each has a time before the choice.
_FIRST_CALLS = 6

Threads = int | Literal["auto"]
Kernel = Callable[..., Any]


def check_threads(threads: object) -> Threads:
    """Return ``threads`` if it is ``"auto"`` or an int in ``[1, NUMBA_NUM_THREADS]``, else raise ``ValueError``."""
    if threads == "auto" and isinstance(threads, str):
        return "auto"
    most = int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
    if isinstance(threads, bool) or not isinstance(threads, int) or not 1 <= threads <= most:
        raise ValueError(
            f"threads must be 'auto' or an integer in [1, {most}] (numba's threads; set NUMBA_NUM_THREADS "
            f"before importing numba for more), got {threads!r}"
        )
    return threads


class KernelThreads:
    """Runs one step with the serial or the parallel kernel, as the ``threads`` setting says (module docstring).

    Parameters
    ----------
    threads : "auto" or int
        See the module docstring.
    rows : int
        Rows of the vector env; below :data:`PARALLEL_ROWS` only the serial kernel runs.
    clock : callable, optional
        Seconds (``time.perf_counter``); the tests pass a fake one.
    """

    def __init__(self, threads: object, rows: int, clock: Callable[[], float] = time.perf_counter) -> None:
        self.threads = check_threads(threads)
        self._small = rows < PARALLEL_ROWS
        self._clock = clock
        self._seconds: list[float | None] = [None, None]  # per call: serial, parallel
        self._mode = 0
        self._fresh = False  # whether the time of the mode in use was taken since it was chosen
        self._calls = 0
        self._interval = PROBE_CALLS

    @property
    def parallel(self) -> bool:
        """Whether the next step (apart from a timing of the other mode) runs the parallel kernel."""
        if self._small or self.threads == 1:
            return False
        if self.threads != "auto":
            return True
        return self._mode == 1 and numba.get_num_threads() > 1

    def run(self, serial: Kernel, parallel: Kernel, *args: Any) -> Any:
        """Return ``serial(*args)`` or ``parallel(*args)`` (the same numbers either way)."""
        if self._small or self.threads == 1:
            return serial(*args)
        if self.threads != "auto":
            before = numba.get_num_threads()
            numba.set_num_threads(self.threads)
            try:
                return parallel(*args)
            finally:
                numba.set_num_threads(before)
        if numba.get_num_threads() == 1:
            return serial(*args)
        self._calls += 1
        if self._calls <= _FIRST_CALLS:
            use = self._calls % 2
        else:
            use = 1 - self._mode if self._calls - _FIRST_CALLS >= self._interval else self._mode
        start = self._clock()
        result = (parallel if use else serial)(*args)
        self._record(use, self._clock() - start)
        return result

    def _record(self, use: int, seconds: float) -> None:
        previous = self._seconds[use]
        if use == self._mode and previous is not None and self._fresh:
            self._seconds[use] = previous + 0.25 * (seconds - previous)  # smoothed: it runs every call
        else:
            self._seconds[use] = seconds  # a fresh timing replaces a stale one
        self._fresh = self._fresh or use == self._mode
        if self._calls < _FIRST_CALLS:
            return
        serial_s, parallel_s = self._seconds
        if serial_s is None or parallel_s is None:  # pragma: no cover - both timed by the first calls
            return
        best = 0 if serial_s <= parallel_s else 1
        probed = use != self._mode or self._calls == _FIRST_CALLS
        switched = best != self._mode
        if switched:  # the other mode was faster when last timed: run it, and time it afresh
            self._mode, self._fresh, self._interval = best, False, PROBE_CALLS
        elif probed:  # the other mode lost again: time it half as often
            self._interval = min(2 * self._interval, MAX_PROBE_CALLS)
        if switched or probed:
            self._calls = _FIRST_CALLS
