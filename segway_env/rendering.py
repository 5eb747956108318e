"""Drawing of the Segway: track, platform, wheels, rider and the reference marker (pygame-ce).

pygame is imported lazily, so the env works without the ``render`` extra until ``render()`` is
called; a missing pygame gives the exact install command.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["SegwayRenderer"]

_WIDTH, _HEIGHT = 800, 400
_GROUND_Y = 340  # px, top of the track
_WHEEL_RADIUS = 0.25  # m
_PLATFORM = (0.6, 0.12)  # m, width and height


def _import_pygame() -> Any:
    try:
        import pygame
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ImportError('rendering needs pygame-ce: install it with pip install "segway-gym[render]"') from exc
    return pygame


class SegwayRenderer:
    """Renders one frame per call; ``mode`` is ``"human"`` (a window) or ``"rgb_array"``."""

    def __init__(self, mode: str, track_limit: float, rider_com: float, fps: int) -> None:
        self.pygame = _import_pygame()
        self.mode = mode
        self.fps = fps
        self.track_limit = track_limit
        self.rider_length = 2.0 * rider_com  # the rod's centre of mass is at its middle
        view = 2.0 * (track_limit + 0.5)
        self.scale = min(_WIDTH / view, (_GROUND_Y - 20) / (self.rider_length + 2 * _WHEEL_RADIUS + 0.3))
        self.window: Any = None
        self.clock: Any = None
        if mode == "human":
            self.pygame.display.init()
            self.window = self.pygame.display.set_mode((_WIDTH, _HEIGHT))
            self.clock = self.pygame.time.Clock()
        self.surface = self.pygame.Surface((_WIDTH, _HEIGHT))
        self.font: Any = None

    def _px(self, x: float, y: float) -> tuple[int, int]:
        return round(_WIDTH / 2 + x * self.scale), round(_GROUND_Y - y * self.scale)

    def draw(self, state: NDArray[np.float64], reference: float, rider_mass: float) -> NDArray[np.uint8] | None:
        """Draw ``state = [x, ẋ, θ, θ̇]`` with the reference marker at ``reference`` m."""
        pg = self.pygame
        gfx = pg.draw
        surf = self.surface
        surf.fill((245, 245, 245))
        x, theta = float(state[0]), float(state[2])
        # track with its ends and 1 m ticks
        gfx.line(surf, (60, 60, 60), self._px(-self.track_limit, 0), self._px(self.track_limit, 0), 3)
        for tick in range(-int(self.track_limit), int(self.track_limit) + 1):
            px, py = self._px(tick, 0)
            gfx.line(surf, (120, 120, 120), (px, py), (px, py + (10 if tick == 0 else 6)), 1)
        for end in (-self.track_limit, self.track_limit):
            gfx.line(surf, (200, 40, 40), self._px(end, 0), self._px(end, 0.4), 3)
        # reference marker: a flag on the track
        rx, ry = self._px(reference, 0)
        gfx.line(surf, (30, 140, 30), (rx, ry), (rx, ry - 70), 2)
        gfx.polygon(surf, (30, 160, 30), [(rx, ry - 70), (rx + 18, ry - 62), (rx, ry - 54)])
        # wheels and platform
        wheel_r = max(2, int(_WHEEL_RADIUS * self.scale))
        cx, cy = self._px(x, _WHEEL_RADIUS)
        gfx.circle(surf, (40, 40, 40), (cx, cy), wheel_r)
        angle = -x / _WHEEL_RADIUS  # rolling without slip, drawn as a spoke
        gfx.line(
            surf,
            (200, 200, 200),
            (cx, cy),
            (cx + int(wheel_r * math.cos(angle)), cy + int(wheel_r * math.sin(angle))),
            2,
        )
        pw, ph = _PLATFORM
        top = _WHEEL_RADIUS + ph / 2
        left, ptop = self._px(x - pw / 2, top + ph / 2)
        gfx.rect(surf, (70, 90, 160), pg.Rect(left, ptop, int(pw * self.scale), max(2, int(ph * self.scale))))
        # rider: a rod from the pivot, tilted by theta towards +x
        base = (x, top + ph / 2)
        tip = (x + self.rider_length * math.sin(theta), base[1] + self.rider_length * math.cos(theta))
        width = max(3, int(0.12 * self.scale * (rider_mass / 100.0) ** 0.5))
        gfx.line(surf, (210, 120, 60), self._px(*base), self._px(*tip), width)
        gfx.circle(surf, (210, 120, 60), self._px(*tip), max(4, int(0.14 * self.scale)))
        com = (x + 0.5 * self.rider_length * math.sin(theta), base[1] + 0.5 * self.rider_length * math.cos(theta))
        gfx.circle(surf, (20, 20, 20), self._px(*com), 3)
        return self._present(surf)

    def _present(self, surf: Any) -> NDArray[np.uint8] | None:
        """Show the finished frame in the window (``human``) or return it as an RGB array."""
        if self.mode == "human":
            assert self.window is not None and self.clock is not None
            self.window.blit(surf, (0, 0))
            self.pygame.event.pump()
            self.pygame.display.flip()
            self.clock.tick(self.fps)
            return None
        return np.transpose(np.array(self.pygame.surfarray.pixels3d(surf)), axes=(1, 0, 2)).copy()

    def close(self) -> None:
        if self.window is not None:
            self.pygame.display.quit()
            self.window = None
