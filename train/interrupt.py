"""Ctrl-C and SIGTERM during training: a flag that the training loop checks at safe points.

A signal handler that raises (Python's default ``KeyboardInterrupt``) can fire inside any code:
inside a numba-compiled kernel the exception surfaces as ``SystemError: ... returned a result with
an exception set``, inside SB3's update or a file write it leaves a half-done state. Here the
handler only records the signal; :func:`stop_callback` makes ``model.learn`` return at the next env
step (or right after the update or evaluation in progress), and the caller saves a checkpoint and
exits with status 130. A second signal stops at once (``KeyboardInterrupt``), without a checkpoint.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

__all__ = ["EXIT_INTERRUPTED", "StopRequest", "deferred_interrupts", "stop_callback", "stop_requested"]

#: Exit status of an interrupted run (128 + SIGINT, what shells report for Ctrl-C).
EXIT_INTERRUPTED = 130
_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """Whether (and by which signal) a stop was asked for."""

    def __init__(self) -> None:
        self.signum: int | None = None
        #: What the user does next, printed with the checkpoint's path.
        self.hint = "continue with --resume"

    @property
    def requested(self) -> bool:
        return self.signum is not None

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name if self.signum is not None else "none"

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt  # the second signal: the user insists
        self.signum = signum
        # os.write, not print: a handler may run in the middle of another write to sys.stderr.
        note = f"\n{self.name}: stopping at the next safe point to save a checkpoint (again: stop at once, without)\n"
        os.write(2, note.encode())


_active: StopRequest | None = None


@contextmanager
def deferred_interrupts() -> Iterator[StopRequest]:
    """Turn SIGINT and SIGTERM into a :class:`StopRequest` for the duration of the block.

    Nested blocks share the outer request. Outside the main thread (where Python cannot set
    signal handlers, e.g. a Ray Tune trainable) the request is never set and signals act as usual.
    """
    global _active
    if _active is not None:
        yield _active
        return
    request = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield request
        return
    previous = {s: signal.signal(s, request._handle) for s in _SIGNALS}
    _active = request
    try:
        yield request
    finally:
        _active = None
        for s, handler in previous.items():
            signal.signal(s, handler)


def stop_requested() -> bool:
    """Whether a signal arrived inside the active :func:`deferred_interrupts` block (for loops without SB3)."""
    return _active is not None and _active.requested


def stop_callback(request: StopRequest) -> Any:
    """An SB3 callback that ends ``learn`` once ``request`` is set.

    For an on-policy algorithm (PPO, RecurrentPPO) the steps of a rollout cut short are thrown
    away by SB3, so the callback sets ``num_timesteps`` back to the rollout's start: the
    checkpoint's step count is the steps its policy was trained on.
    """

    class StopOnRequest(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self._rollout_start = 0

        def _on_rollout_start(self) -> None:
            self._rollout_start = self.model.num_timesteps

        def _on_step(self) -> bool:
            if not request.requested:
                return True
            if isinstance(self.model, OnPolicyAlgorithm):
                self.model.num_timesteps = self._rollout_start
            return False

    return StopOnRequest()
