r"""Wheeled rigid-body Segway on terrain (``SegwayWheeled-v0``): beyond the paper's cart on a track.

The cart of :mod:`segway_env.rigid` slides on a groove and is pushed by a force. Here the same
platform rides on a wheel that rolls on the ground with Coulomb friction and is driven by a motor
torque, over slopes, bumps or rough ground (:mod:`segway_env.terrain`) — the paper's "rough
terrain" future direction (§7). Everything is built from pymunk bodies, joints and contacts:

- **Wheel**: a disc of radius ``R`` and mass ``m_w`` (part of the paper's ``M``), moment
  ``½ m_w R²``, with a circle shape of friction coefficient ``μ`` against the ground segments.
- **Platform**: the remaining ``M − m_w`` on the wheel's axle (a pivot joint), its rotation locked
  like the paper's cart, so the motor's reaction torque is taken by the platform and never reaches
  the rider (on a real Segway it acts on the rider's frame).
- **Rider**: the rod of :mod:`segway_env.rigid`, on a pivot at the axle.
- **Input**: the env's force ``F`` (N, after clipping, saturation and delay) becomes the wheel
  torque ``τ = F R`` (N·m), so on flat ground, without slip and neglecting the wheel's inertia,
  the ground pushes with ``F`` as in the paper. The viscous friction ``b`` acts as a rolling
  resistance torque ``−b R² ω_w`` (a force ``−b ẋ`` at the ground when rolling).

What the Lagrangian model leaves out and this world contains (``docs/rigid_body.md``): the wheel's
rotational inertia (``J/R² = ½ m_w`` of extra effective mass), traction limited to ``μ N`` (wheel
spin under hard acceleration, less grip when the wheel unloads), the gravity component along a
slope (a steady force the controller must hold), vertical motion of the axle over bumps and rough
ground (which pumps the pendulum through its pivot), loss of contact, and the contact solver's own
compliance. The observation stays ``[x, ẋ, θ, θ̇]``: ``x`` the horizontal axle position, ``θ`` the
rider's tilt from the *vertical*, not from the ground normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from segway_env.params import SegwayParams
from segway_env.rigid import (
    PickleByReplay,
    PymunkWorld,
    SegwayRigidEnv,
    check_positive_int,
    check_state,
    import_pymunk,
)
from segway_env.terrain import Terrain, make_terrain

__all__ = [
    "ROUGH_TERRAIN_SEED",
    "WHEELED_SOLVER_ITERATIONS",
    "WHEELED_SUBSTEPS",
    "SegwayWheeledEnv",
    "WheelParams",
    "WheeledSegway",
]

FloatArray = NDArray[np.float64]

#: Default sub-steps per control period of the wheeled env (``h = 0.5 ms`` at ``dt = 0.01`` s).
WHEELED_SUBSTEPS = 20
#: Default solver iterations of the wheeled env: the 106 kg load on a 4 kg wheel converges slowly.
WHEELED_SOLVER_ITERATIONS = 30

#: Seed of the first episode of the evaluator's ``rough-terrain`` scenario (``eval.scenarios.SEED_BASE``).
ROUGH_TERRAIN_SEED = 110_000
#: Allowed contact overlap, m (pymunk's default 0.1 is in "pixels": far too loose in metres).
_COLLISION_SLOP = 1.0e-3


@dataclass(frozen=True)
class WheelParams:
    """The wheel of :class:`WheeledSegway`.

    Attributes
    ----------
    radius : float
        Wheel radius ``R``, m (a Segway i2 wheel: about 0.24 m).
    mass : float
        Wheel mass ``m_w``, kg; taken out of the paper's platform mass ``M``, so ``mass < M``.
    friction : float
        Coulomb friction coefficient ``μ`` of tyre on ground (rubber on asphalt: about 0.8–1).
    """

    radius: float = 0.24
    mass: float = 4.0
    friction: float = 0.9

    def __post_init__(self) -> None:
        for name in ("radius", "mass", "friction"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f"WheelParams.{name} must be a finite number > 0, got {v!r}")

    @property
    def moment(self) -> float:
        """Moment of inertia of a solid disc, ``½ m_w R²``, kg·m²."""
        return 0.5 * self.mass * self.radius**2


def _segment_distance(px: float, py: float, xs: FloatArray, ys: FloatArray) -> float:
    """Smallest distance (m) from the point ``(px, py)`` to the polyline ``(xs, ys)``."""
    ax, ay, bx, by = xs[:-1], ys[:-1], xs[1:], ys[1:]
    dx, dy = bx - ax, by - ay
    t = np.clip(((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
    return float(np.min(np.hypot(ax + t * dx - px, ay + t * dy - py)))


class WheeledSegway(PickleByReplay):
    """The platform and rider on a wheel rolling on a terrain polyline, as a pymunk space.

    Parameters
    ----------
    params : SegwayParams
        Physical parameters; ``M`` is the platform plus the wheel, ``b`` the rolling resistance.
    wheel : WheelParams
        Wheel radius, mass and friction; ``wheel.mass`` must be below ``params.M``.
    ground : tuple of two arrays
        The terrain polyline ``(xs, ys)`` in m (:meth:`segway_env.terrain.Terrain.profile`).
    state : array_like, shape (4,)
        Initial ``[x, ẋ, θ, θ̇]``; the wheel is placed touching the ground below ``x``, rolling
        along it at horizontal speed ``ẋ``.
    iterations : int, optional
        pymunk solver iterations per sub-step.

    Examples
    --------
    >>> from segway_env.terrain import Terrain
    >>> ground = Terrain().profile(np.random.default_rng(0))
    >>> world = WheeledSegway(SegwayParams(), WheelParams(), ground, [0.0, 0.0, 0.0, 0.0])
    >>> world.advance(force=100.0, push=0.0, dt=0.01, substeps=10)
    >>> bool(world.state[1] > 0.0 and world.state[2] < 0.0)  # drives forward, rider tilts back
    True
    """

    def __init__(
        self,
        params: SegwayParams,
        wheel: WheelParams,
        ground: tuple[FloatArray, FloatArray],
        state: ArrayLike,
        *,
        iterations: int = WHEELED_SOLVER_ITERATIONS,
    ) -> None:
        if not isinstance(params, SegwayParams):
            raise TypeError(f"params must be a SegwayParams, got {type(params).__name__}")
        if not isinstance(wheel, WheelParams):
            raise TypeError(f"wheel must be a WheelParams, got {type(wheel).__name__}")
        if wheel.mass >= params.M:
            raise ValueError(
                f"wheel.mass={wheel.mass} kg must be below the platform mass params.M={params.M} kg "
                "(the wheel is part of M); use a lighter wheel"
            )
        xs, ys = (np.asarray(a, dtype=np.float64) for a in ground)
        if xs.ndim != 1 or xs.shape != ys.shape or xs.size < 2 or not np.all(np.diff(xs) > 0):
            raise ValueError("ground must be two 1-D arrays (xs, ys) of equal length >= 2 with increasing xs (m)")
        pymunk = import_pymunk()
        self.params, self.wheel_params = params, wheel
        self.ground_x, self.ground_y = xs, ys
        s = check_state("state", state)

        self.space = pymunk.Space()
        self.space.iterations = check_positive_int("iterations", iterations)
        self.space.gravity = (0.0, -params.g)
        self.space.collision_slop = _COLLISION_SLOP
        self.wheel = pymunk.Body(wheel.mass, wheel.moment)
        self.platform = pymunk.Body(params.M - wheel.mass, math.inf)
        self.rider = pymunk.Body(params.m, params.I)
        tyre = pymunk.Circle(self.wheel, wheel.radius)
        tyre.friction = wheel.friction
        tyre.elasticity = 0.0
        segments = []
        for k in range(xs.size - 1):
            seg = pymunk.Segment(self.space.static_body, (xs[k], ys[k]), (xs[k + 1], ys[k + 1]), 0.0)
            seg.friction = 1.0  # pymunk multiplies the two coefficients: μ is the tyre's
            seg.elasticity = 0.0
            segments.append(seg)
        self.axle = pymunk.PivotJoint(self.platform, self.wheel, (0.0, 0.0), (0.0, 0.0))
        self.pivot = pymunk.PivotJoint(self.platform, self.rider, (0.0, 0.0), (0.0, -params.l))
        self.space.add(self.wheel, self.platform, self.rider, tyre, *segments, self.axle, self.pivot)
        self._place(s)
        self._start_log(params, wheel, (xs, ys), s, iterations=iterations)

    def ground_height(self, x: float) -> float:
        """Terrain height below ``x`` (m), linear between the polyline's points."""
        return float(np.interp(x, self.ground_x, self.ground_y))

    def _axle_height(self, x: float) -> float:
        """Height of the axle above ``x`` with the wheel touching the ground (bisection, 1 µm)."""
        radius = self.wheel_params.radius
        near = np.abs(self.ground_x - x) <= radius + 2.0 * float(np.max(np.diff(self.ground_x)))
        lo = float(np.max(self.ground_y[near], initial=self.ground_height(x)))
        hi = lo + 2.0 * radius
        while hi - lo > 1e-6:
            mid = 0.5 * (lo + hi)
            if _segment_distance(x, mid, self.ground_x, self.ground_y) < radius:
                lo = mid
            else:
                hi = mid
        return hi

    def _place(self, s: FloatArray) -> None:
        x, xdot, theta, omega = (float(v) for v in s)
        length, radius = self.params.l, self.wheel_params.radius
        y = self._axle_height(x)
        dx = 1e-3
        grade = (self.ground_height(x + dx) - self.ground_height(x - dx)) / (2 * dx)
        velocity = (xdot, xdot * grade)  # rolling along the ground
        for body in (self.wheel, self.platform):
            body.position = (x, y)
            body.velocity = velocity
        self.wheel.angular_velocity = -xdot * math.hypot(1.0, grade) / radius
        self.rider.position = (x + length * math.sin(theta), y + length * math.cos(theta))
        self.rider.angle = -theta
        self.rider.angular_velocity = -omega
        self.rider.velocity = (
            velocity[0] + length * math.cos(theta) * omega,
            velocity[1] - length * math.sin(theta) * omega,
        )

    @property
    def state(self) -> FloatArray:
        """``[x, ẋ, θ, θ̇]``: horizontal axle position and speed, rider tilt from the vertical."""
        return np.array(
            [self.platform.position.x, self.platform.velocity.x, -self.rider.angle, -self.rider.angular_velocity]
        )

    @property
    def clearance(self) -> float:
        """Gap between the tyre and the ground, m (negative: overlap within the contact slop)."""
        pos = self.wheel.position
        return _segment_distance(pos.x, pos.y, self.ground_x, self.ground_y) - self.wheel_params.radius

    @property
    def slip_speed(self) -> float:
        """Speed of the tyre's surface relative to the ground at the bottom, m/s (0 when rolling)."""
        return float(self.wheel.velocity.x + self.wheel.angular_velocity * self.wheel_params.radius)

    def advance(self, *, force: float, push: float, dt: float, substeps: int) -> None:
        """Step ``substeps`` times over ``dt`` s with the wheel torque ``τ = force·R`` and ``push`` held.

        The torque, the rolling resistance ``−b R² ω_w`` and the push are re-applied every sub-step.
        """
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0 s, got {dt!r}")
        check_positive_int("substeps", substeps)
        if not (math.isfinite(force) and math.isfinite(push)):
            raise ValueError(f"force and push must be finite (N), got force={force!r}, push={push!r}")
        self._log.append(("advance", force, push, dt, substeps))
        h = dt / substeps
        radius, b = self.wheel_params.radius, self.params.b
        for _ in range(substeps):
            # forward driving is a clockwise (negative) wheel torque in pymunk's frame
            self.wheel.torque = -force * radius - b * radius * radius * self.wheel.angular_velocity
            if push:
                self.rider.apply_force_at_world_point((push, 0.0), self.rider.position)
            self.space.step(h)


class SegwayWheeledEnv(SegwayRigidEnv):
    """``SegwayWheeled-v0``: the Segway task on a wheel rolling over terrain (pymunk).

    Observation, action, reward, references, disturbances, termination and ``info`` are those of
    :class:`segway_env.SegwayEnv`; the action's force ``F = a · max_force`` N is applied as the
    wheel torque ``F R``. ``info["force"]`` is that equivalent ground force in N. The terrain's
    random roughness is drawn at every reset from a generator spawned from ``np_random`` (the
    env's own draws, hence its rider masses, references and pushes, stay those of ``Segway-v0``).

    Parameters
    ----------
    render_mode : {"human", "rgb_array"} or None
        Frames show the terrain, the rolling wheel and the rider
        (:class:`segway_env.terrain_rendering.TerrainRenderer`).
    terrain : str or Terrain, optional
        ``"flat"``, ``"slope"`` (5 % climb), ``"bumps"`` (4 cm humps every 1.5 m), ``"rough"``
        (4 cm humps every 1.5 m plus 1 cm random roughness) or a :class:`segway_env.terrain.Terrain`.
    wheel : WheelParams, optional
        Wheel radius (m), mass (kg, part of ``params.M``) and tyre friction coefficient.
    substeps, solver_iterations : int, optional
        pymunk sub-steps per control period (default :data:`WHEELED_SUBSTEPS`, ``h = 0.5 ms``) and
        solver iterations (default :data:`WHEELED_SOLVER_ITERATIONS`), chosen by measurement
        (``docs/rigid_body.md``): with 10 and 10 the flat-ground run drifts 1 cm from its
        Lagrangian equivalent over 10 s, with 20 and 30 under 1 mm.
    **kwargs
        Every other keyword argument of :class:`segway_env.SegwayEnv`.

    Examples
    --------
    >>> import gymnasium as gym
    >>> import segway_env
    >>> env = gym.make("SegwayWheeled-v0", terrain="rough")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, env.unwrapped.terrain.roughness
    ((6,), 0.01)

    Version History
    ---------------
    - v0: initial release (pymunk 7, 20 sub-steps, 30 solver iterations, 0.24 m / 4 kg wheel, μ = 0.9).
    """

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        terrain: str | Terrain = "flat",
        wheel: WheelParams | None = None,
        substeps: int = WHEELED_SUBSTEPS,
        solver_iterations: int = WHEELED_SOLVER_ITERATIONS,
        **kwargs: Any,
    ) -> None:
        self.terrain = make_terrain(terrain)
        if wheel is not None and not isinstance(wheel, WheelParams):
            raise TypeError(f"wheel must be a WheelParams or None, got {type(wheel).__name__}")
        self.wheel = wheel or WheelParams()
        super().__init__(render_mode, substeps=substeps, solver_iterations=solver_iterations, **kwargs)
        if self.terrain.extent <= self.track_limit + self.wheel.radius:
            raise ValueError(
                f"terrain.extent={self.terrain.extent} m must exceed track_limit + wheel radius = "
                f"{self.track_limit + self.wheel.radius} m; use a longer terrain"
            )
        if self.wheel.mass >= self.params.M:
            raise ValueError(f"wheel.mass={self.wheel.mass} kg must be below params.M={self.params.M} kg")
        self.wheeled_world: WheeledSegway | None = None

    def _make_world(self) -> PymunkWorld:
        rng = self.np_random.spawn(1)[0] if self.terrain.is_random else np.random.default_rng(0)
        self.wheeled_world = WheeledSegway(
            self._plant, self.wheel, self.terrain.profile(rng), self._state, iterations=self.solver_iterations
        )
        return self.wheeled_world

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is not None and self._renderer is None:
            from segway_env.terrain_rendering import TerrainRenderer

            self._renderer = TerrainRenderer(
                self.render_mode,
                self.track_limit,
                self.params.l,
                self.metadata["render_fps"],
                lambda: self.wheeled_world,
            )
        return super().render()
