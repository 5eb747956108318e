"""Frames of ``SegwayWheeled-v0``: the ground profile, the rolling wheel and the rider (pygame)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from segway_env.rendering import SegwayRenderer

if TYPE_CHECKING:
    from segway_env.wheeled import WheeledSegway

__all__ = ["TerrainRenderer"]


class TerrainRenderer(SegwayRenderer):
    """:class:`segway_env.rendering.SegwayRenderer` drawing the ground profile and the real wheel."""

    def __init__(
        self,
        mode: str,
        track_limit: float,
        rider_com: float,
        fps: int,
        world: Callable[[], WheeledSegway | None],
    ) -> None:
        super().__init__(mode, track_limit, rider_com, fps)
        self._world = world

    def draw(self, state: NDArray[np.float64], reference: float, rider_mass: float) -> NDArray[np.uint8] | None:
        """Draw the terrain, wheel, platform and rider of the current world (``state`` for the tilt)."""
        world = self._world()
        if world is None:  # before the first reset: the flat-track drawing of the base class
            return super().draw(state, reference, rider_mass)
        pg, gfx, surf = self.pygame, self.pygame.draw, self.surface
        surf.fill((235, 242, 250))
        # ground: filled polygon under the profile, clipped to the view
        view = self.track_limit + 0.6
        inside = np.abs(world.ground_x) <= view
        pts = [
            self._px(float(x), float(y)) for x, y in zip(world.ground_x[inside], world.ground_y[inside], strict=True)
        ]
        bottom = surf.get_height()
        gfx.polygon(surf, (150, 125, 95), [(pts[0][0], bottom), *pts, (pts[-1][0], bottom)])
        gfx.lines(surf, (70, 55, 40), False, pts, 3)
        for end in (-self.track_limit, self.track_limit):
            h = world.ground_height(end)
            gfx.line(surf, (200, 40, 40), self._px(end, h), self._px(end, h + 0.4), 3)
        rx, ry = self._px(reference, world.ground_height(reference))
        gfx.line(surf, (30, 140, 30), (rx, ry), (rx, ry - 70), 2)
        gfx.polygon(surf, (30, 160, 30), [(rx, ry - 70), (rx + 18, ry - 62), (rx, ry - 54)])
        # wheel, level platform on the axle, then the spoke at the wheel's true angle on top
        centre = world.wheel.position
        cx, cy = self._px(centre.x, centre.y)
        wheel_r = max(2, round(world.wheel_params.radius * self.scale))
        gfx.circle(surf, (40, 40, 40), (cx, cy), wheel_r)
        pw, ph = 0.6, 0.1
        left, top = self._px(centre.x - pw / 2, centre.y + ph / 2)
        gfx.rect(surf, (70, 90, 160), pg.Rect(left, top, round(pw * self.scale), max(2, round(ph * self.scale))))
        angle = world.wheel.angle
        gfx.line(
            surf,
            (230, 230, 230),
            (cx, cy),
            (cx + round(wheel_r * math.cos(angle)), cy - round(wheel_r * math.sin(angle))),
            2,
        )
        theta = float(state[2])
        tip = (centre.x + self.rider_length * math.sin(theta), centre.y + self.rider_length * math.cos(theta))
        width = max(3, int(0.12 * self.scale * (rider_mass / 100.0) ** 0.5))
        gfx.line(surf, (210, 120, 60), (cx, cy), self._px(*tip), width)
        gfx.circle(surf, (210, 120, 60), self._px(*tip), max(4, int(0.14 * self.scale)))
        return self._present(surf)
