"""How :class:`~segway_env.vector.SegwayVectorEnv` spreads its compiled step over numba's threads.

The step kernel exists twice, compiled from one source (:mod:`segway_env.kernel`): a serial loop
on the calling thread and a ``prange`` loop on numba's threads. Both give the same bits for every
row, so the choice between them changes the speed and nothing else. :class:`KernelThreads` makes
the choice per step from the ``threads`` setting of the vector env:

- ``"auto"`` (the default): time every step and run the mode that takes less time per call.
  It starts serial (no other thread needed). The mode in use keeps its last :data:`WINDOW`
  timings; its time per call is their mean without the slowest (a mean, because throughput is
  what counts and a parallel loop on busy cores is slow on some calls only; without the slowest,
  because one preempted call must not decide). Now and then the other mode is *probed*: up to
  :data:`PROBE_TIMINGS` calls, which take over only if each was faster than the mode in use's time
  per call, less :data:`MARGIN`; a probe stops at its first call that was not, so probing the
  parallel loop on a loaded machine (one call there can cost ten serial ones, and its spinning
  workers more after it) costs one call. The interval between probes grows :data:`BACKOFF` times
  each time the probed mode loses, from :data:`PROBE_CALLS` up to :data:`MAX_PROBE_CALLS` calls,
  and after a probe that cost much more than the mode in use would have, at once to the calls
  over which that extra time is :data:`PROBE_SHARE` of the step time.
  The parallel loop, the mode that a busy machine can make many times slower, is also probed at
  once when the median of its last :data:`RECENT` calls rises by :data:`DRIFT` over its median
  when it was chosen: cores that get busy send the step back to the serial loop within a few
  calls.
- ``1``: always the serial loop (nothing runs on other threads).
- ``k >= 2``: always the parallel loop on ``k`` of numba's threads (at most
  ``numba.config.NUMBA_NUM_THREADS``, set by the environment variable ``NUMBA_NUM_THREADS``
  before numba is imported).

Below :data:`PARALLEL_ROWS` rows the serial loop always runs (a parallel region costs more than
it saves).

Threading layer. The parallel loop runs on numba's threading layer, numba's own choice unless
``NUMBA_THREADING_LAYER`` says otherwise: ``omp`` when an OpenMP runtime is found (GNU OpenMP on
Linux), else ``tbb`` or ``workqueue``. GNU OpenMP's workers spin on their core while they wait,
inside a parallel region and for a while after it; on a machine whose cores are busy with other
processes, a parallel step then waits for workers that are not running and is many times slower
than the serial loop, which is why ``"auto"`` watches it. Nothing here changes a process-wide
setting (the same variables steer other OpenMP users of the process, such as torch): a user who
fixes ``threads=k`` on a shared machine sets ``OMP_WAIT_POLICY=passive`` (workers sleep while
they wait) or ``NUMBA_THREADING_LAYER=workqueue`` in the environment before the process starts.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any, Literal, cast

import numba

__all__ = [
    "BACKOFF",
    "DRIFT",
    "MARGIN",
    "MAX_PROBE_CALLS",
    "PARALLEL_ROWS",
    "PROBE_CALLS",
    "PROBE_SHARE",
    "PROBE_TIMINGS",
    "RECENT",
    "WINDOW",
    "KernelThreads",
    "check_threads",
]

#: Rows from which the parallel loop may run (below it a parallel region costs more than it saves).
PARALLEL_ROWS = 256
#: Calls of the mode in use between two probes of the other mode, after a switch (``threads="auto"``).
PROBE_CALLS = 32
#: The longest interval between two probes, in calls.
MAX_PROBE_CALLS = 4096
#: Each probe the other mode loses makes the interval this many times longer.
BACKOFF = 4
#: The share of the step time a lost probe may cost: the interval after it is long enough for that.
PROBE_SHARE = 0.01
#: Recent timings of the mode in use: their mean, without the slowest, is its time per call.
WINDOW = 8
#: Calls of the other mode in one probe; each must beat the mode in use's time per call.
PROBE_TIMINGS = 4
#: How much faster (a fraction) the probed mode must be to take over: hysteresis against noise.
MARGIN = 0.05
#: The parallel loop in use is probed against the serial one at once when the median of its last
#: :data:`RECENT` calls exceeds its median when chosen by this fraction (the machine got busy).
DRIFT = 0.5
#: Calls in that median (two slow calls of three move it; one preempted call does not).
RECENT = 3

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
        self._mode = 0  # serial first: it needs no other thread
        self._recent: list[float] = []  # the last WINDOW timings of the mode in use, oldest first
        self._chosen = 0.0  # the median of those timings when the mode in use was last chosen or confirmed
        self._probe: list[float] | None = None  # the timings of the probe under way, if any
        self._calls = 0  # calls of the mode in use since the last choice
        self._interval = WINDOW  # the first probe as soon as the serial loop has a full window

    @property
    def parallel(self) -> bool:
        """Whether the next step (apart from a probe of the other mode) runs the parallel kernel."""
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
        use = self._mode if self._probe is None else 1 - self._mode
        start = self._clock()
        result = (parallel if use else serial)(*args)
        seconds = self._clock() - start
        if self._probe is None:
            self._record(seconds)
        else:
            self._probed(seconds)
        return result

    def _record(self, seconds: float) -> None:
        """A timing of the mode in use: keep the window; start a probe when one is due, or when the parallel
        loop got slow."""
        recent = self._recent
        recent.append(seconds)
        if len(recent) > WINDOW:
            del recent[0]
        self._calls += 1
        if len(recent) < WINDOW:
            return
        if not self._chosen:
            self._chosen = _median(recent)
        due = self._calls >= self._interval
        if due or (self._mode == 1 and _median(recent[-RECENT:]) > (1.0 + DRIFT) * self._chosen):
            self._probe = []

    def _probed(self, seconds: float) -> None:
        """A timing of the other mode in a probe: it takes over if each of its calls took less than the mode in
        use's time per call, less :data:`MARGIN`; the probe ends at the first call that did not.

        The mode in use's time per call is the mean of its window without its slowest call: a mean, because
        throughput is what counts and a parallel loop on busy cores is slow on some calls only; without the
        slowest, because one preempted call must not hand the step to a slower mode. Every probe call must
        win, because a parallel call on busy cores costs more than its own time: GNU OpenMP's workers go on
        spinning after the region, on the cores the serial loop and the other processes need.
        """
        probe = cast(list[float], self._probe)
        probe.append(seconds)
        recent = self._recent
        per_call = (sum(recent) - max(recent)) / (len(recent) - 1) if len(recent) > 1 else recent[0]
        if seconds >= (1.0 - MARGIN) * per_call:
            self._settle(switch=False, extra=sum(probe) - len(probe) * per_call, per_call=per_call)
        elif len(probe) == PROBE_TIMINGS:
            self._settle(switch=True)

    def _settle(self, *, switch: bool, extra: float = 0.0, per_call: float = 1.0) -> None:
        """End the probe: switch to the probed mode (probed again soon) or keep the mode in use.

        A lost probe makes the interval :data:`BACKOFF` times longer, and at least long enough that the
        probe's ``extra`` seconds (beyond what the mode in use, ``per_call`` s per call, would have taken)
        are :data:`PROBE_SHARE` of the interval's time.
        """
        if switch:
            self._mode = 1 - self._mode
            self._recent = list(cast(list[float], self._probe))
            self._interval = PROBE_CALLS
        else:
            backoff = BACKOFF * max(self._interval, PROBE_CALLS // BACKOFF)
            share = math.ceil(extra / (PROBE_SHARE * per_call)) if per_call > 0.0 else MAX_PROBE_CALLS
            self._interval = min(max(backoff, share), MAX_PROBE_CALLS)
        self._chosen = _median(self._recent)
        self._probe = None
        self._calls = 0


def _median(values: list[float]) -> float:
    return sorted(values)[len(values) // 2]
