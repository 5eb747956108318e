"""A plain-text progress bar on stderr for the leaderboard (no dependency)."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """A plain-text progress bar on stderr (no dependency); ``total`` in env steps."""

    def __init__(self, total: int, enabled: bool = True, width: int = 30) -> None:
        self.total = max(1, total)
        self.done = 0
        self.enabled = enabled
        self.width = width
        self.label = ""
        self._last = -1.0
        self._last_frac = -1.0
        self._tty = sys.stderr.isatty()
        self._start = time.perf_counter()

    def update(self, steps: int) -> None:
        """Count ``steps`` more env steps."""
        self.done = min(self.total, self.done + steps)
        self._draw()

    def advance_to(self, done: int) -> None:
        """Jump to ``done`` steps (episodes that fell early finish their share at once)."""
        self.done = min(self.total, max(self.done, done))
        self._draw(force=True)

    def redraw(self) -> None:
        """Draw the bar now (after a label change)."""
        self._draw(force=True)

    def _draw(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        frac = self.done / self.total
        if self._tty:
            if not force and now - self._last < 0.2:
                return
        elif frac - self._last_frac < 0.1 and not (frac >= 1.0 > self._last_frac):
            return  # a log file gets one line per 10 %, not a redraw every 0.2 s
        self._last = now
        self._last_frac = frac
        bar = "#" * int(frac * self.width)
        line = f"[{bar:<{self.width}}] {100 * frac:5.1f}% {now - self._start:6.1f} s  {self.label[:40]:<40}"
        sys.stderr.write(f"\r{line}" if self._tty else f"{line.rstrip()}\n")
        sys.stderr.flush()

    def close(self) -> None:
        """Finish the line."""
        if self.enabled:
            self.advance_to(self.total)
            if self._tty:
                sys.stderr.write("\n")
            sys.stderr.flush()
