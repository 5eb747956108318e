r"""Rigid-body backend: the cart and rider built from pymunk bodies and joints (``SegwayRigid-v0``).

The Lagrangian model of :mod:`segway_env.dynamics` is derived by hand. This module simulates the
same machine with pymunk (Chipmunk2D), from bodies and constraints only; no equation of motion of
ours enters it, which makes it an independent check of the derivation (docs/model.md) and a second,
differently-wrong world for sim-to-sim tests.

The world
---------
- **Cart**: a body of mass ``M`` with infinite moment of inertia (rotation locked), held on a
  horizontal :class:`pymunk.GrooveJoint` through the origin. Its position is ``x``.
- **Rider**: a body of mass ``m`` and moment ``I`` about its centre of mass, joined to the cart by a
  :class:`pymunk.PivotJoint` whose anchor lies ``l`` below the rider's centre of mass. pymunk angles
  are counter-clockwise, the tilt ``θ`` is positive leaning towards +x, so ``θ = −angle``.
- **Forces**, re-applied at every sub-step because pymunk clears them after each step: the cart
  force ``F`` and the viscous friction ``−b ẋ`` on the cart (``ẋ`` read at the start of the
  sub-step), the push ``P`` at the rider's centre of mass, gravity ``(0, −g)`` from the space.
- No shapes, hence no collisions: the rider cannot hit the ground, as in the Lagrangian model.

pymunk integrates with semi-implicit (symplectic) Euler and solves the joints by sequential
impulses, so its global error is first order in the sub-step ``h``. Against RK4 the difference
halves when ``h`` halves (``tests/segway_env/test_rigid_crosscheck.py`` checks the order), which
is the evidence that the two backends simulate the same physics and differ only by solver error.

Choice of sub-steps and solver iterations (measured, ``docs/rigid_body.md``): with the LQR of the
env's own weights closing the loop on a 1 m step, over 10 s the largest difference from RK4 is
0.41 mm / 0.10 mrad at ``h = 1 ms`` (10 sub-steps per 10 ms control period) and halves with ``h``;
the solver iterations change nothing measurable between 5 and 30 (the chain has two joints), so
the default 10 of pymunk is kept. 10 sub-steps cost about 60 µs per control period.

Energy: pymunk dissipates (a frictionless 1 rad swing loses 153 J of 766 J in 10 s at 1 ms, first
order in ``h``: the velocity-level joint projection), RK4 conserves to 1e-6 J; while balancing the
loss is 0.07 J. Plot and table in ``docs/rigid_body.md``.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from segway_env import kernel
from segway_env.cost import cost_rates, period_reward
from segway_env.env import SegwayEnv
from segway_env.layout import FELL, FORCE, FORCE_LIMIT, N_COST, PUSH, REWARD
from segway_env.params import SegwayParams
from segway_env.rules import applied_force, delayed, fallen

__all__ = [
    "RIGID_SUBSTEPS",
    "SOLVER_ITERATIONS",
    "PickleByReplay",
    "PymunkWorld",
    "RigidSegway",
    "SegwayRigidEnv",
    "import_pymunk",
]

FloatArray = NDArray[np.float64]

#: Default pymunk sub-steps per control period (``h = dt / 10 = 1 ms`` at ``dt = 0.01`` s).
RIGID_SUBSTEPS = 10
#: Default iterations of pymunk's constraint solver per sub-step.
SOLVER_ITERATIONS = 10
#: Half length of the cart's groove, m; far beyond any track limit.
_GROOVE_HALF_LENGTH = 1.0e3


def import_pymunk() -> Any:
    """Import pymunk lazily; a missing installation gets the exact install command."""
    try:
        import pymunk
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ImportError(
            'the rigid-body backend needs pymunk: install it with pip install "segway-gym[pymunk]"'
        ) from exc
    return pymunk


def check_state(name: str, state: ArrayLike) -> FloatArray:
    """Return ``state`` as a finite float64 ``(4,)`` array ``[x, ẋ, θ, θ̇]`` or raise ``ValueError``."""
    s = np.asarray(state, dtype=np.float64)
    if s.shape != (4,) or not np.all(np.isfinite(s)):
        raise ValueError(
            f"{name} must be 4 finite floats [x (m), x_dot (m/s), theta (rad), theta_dot (rad/s)], got {state!r}"
        )
    return s.copy()


def check_positive_int(name: str, value: object) -> int:
    """Return ``value`` if it is an ``int >= 1``, else raise ``ValueError`` naming ``name``."""
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return value


class PymunkWorld(Protocol):
    """What :class:`SegwayRigidEnv` needs of a pymunk world: its state, its rider mass, a step."""

    rider_mass: float

    @property
    def state(self) -> FloatArray:
        """``[x (m), ẋ (m/s), θ (rad), θ̇ (rad/s)]``."""
        ...

    def advance(self, *, force: float, push: float, dt: float, substeps: int) -> None:
        """Step over ``dt`` s with ``force`` (N) and ``push`` (N) held."""
        ...


class PickleByReplay:
    """Pickling of a pymunk world by replaying its inputs, so a copy continues bit-identically.

    pymunk pickles bodies and contacts but not the impulses its solver caches in the joints for
    warm starting, so an unpickled space drifts from the original by about 1e-6 after one step.
    A world instead pickles its constructor arguments and the log of its inputs (``advance`` calls
    and rider-mass changes) and rebuilds itself by replaying them: deterministic, hence exact.
    Replaying a 1000-step episode takes well under a second.
    """

    _init_args: tuple[Any, ...]
    _init_kwargs: dict[str, Any]
    _log: list[tuple[Any, ...]]

    def _start_log(self, *args: Any, **kwargs: Any) -> None:
        self._init_args, self._init_kwargs, self._log = args, kwargs, []

    def __getstate__(self) -> dict[str, Any]:
        return {"args": self._init_args, "kwargs": self._init_kwargs, "log": list(self._log)}

    def __setstate__(self, saved: dict[str, Any]) -> None:
        self.__init__(*saved["args"], **saved["kwargs"])  # type: ignore[misc]
        for entry in saved["log"]:
            if entry[0] == "mass":
                self.rider_mass = entry[1]
            else:
                _, force, push, dt, substeps = entry
                self.advance(force=force, push=push, dt=dt, substeps=substeps)

    # provided by the world classes
    rider: Any  # the rider's pymunk.Body

    @property
    def rider_mass(self) -> float:
        """The rider body's mass, kg."""
        return float(self.rider.mass)

    @rider_mass.setter
    def rider_mass(self, mass: float) -> None:
        if not (math.isfinite(mass) and mass > 0):
            raise ValueError(f"rider_mass must be a finite number > 0 kg, got {mass!r}")
        self.rider.mass = float(mass)
        self._log.append(("mass", float(mass)))  # replayed by __setstate__

    def advance(self, *, force: float, push: float, dt: float, substeps: int) -> None:
        raise NotImplementedError


class RigidSegway(PickleByReplay):
    """The cart-and-rider machine as a pymunk space, stepped with forces held over a period.

    Parameters
    ----------
    params : SegwayParams
        Physical parameters (paper Table 1); ``b`` is applied as a viscous force on the cart.
    state : array_like, shape (4,)
        Initial ``[x (m), ẋ (m/s), θ (rad), θ̇ (rad/s)]``.
    iterations : int, optional
        pymunk constraint-solver iterations per sub-step (default :data:`SOLVER_ITERATIONS`).

    Examples
    --------
    >>> world = RigidSegway(SegwayParams(), [0.0, 0.0, 0.05, 0.0])
    >>> world.advance(force=0.0, push=0.0, dt=0.01, substeps=10)
    >>> bool(world.state[2] > 0.05)  # the rider starts to fall forward
    True
    """

    def __init__(self, params: SegwayParams, state: ArrayLike, *, iterations: int = SOLVER_ITERATIONS) -> None:
        if not isinstance(params, SegwayParams):
            raise TypeError(f"params must be a SegwayParams, got {type(params).__name__}")
        pymunk = import_pymunk()
        self.params = params
        s = check_state("state", state)
        self.space = pymunk.Space()
        self.space.iterations = check_positive_int("iterations", iterations)
        self.space.gravity = (0.0, -params.g)
        self.cart = pymunk.Body(params.M, math.inf)
        self.rider = pymunk.Body(params.m, params.I)
        self.groove = pymunk.GrooveJoint(
            self.space.static_body,
            self.cart,
            (-_GROOVE_HALF_LENGTH, 0.0),
            (_GROOVE_HALF_LENGTH, 0.0),
            (0.0, 0.0),
        )
        self.pivot = pymunk.PivotJoint(self.cart, self.rider, (0.0, 0.0), (0.0, -params.l))
        self.space.add(self.cart, self.rider, self.groove, self.pivot)
        self._place(s)
        self._start_log(params, s, iterations=iterations)

    def _place(self, s: FloatArray) -> None:
        x, xdot, theta, omega = (float(v) for v in s)
        length = self.params.l
        self.cart.position = (x, 0.0)
        self.cart.velocity = (xdot, 0.0)
        self.rider.position = (x + length * math.sin(theta), length * math.cos(theta))
        self.rider.angle = -theta
        self.rider.angular_velocity = -omega
        # velocity of the centre of mass (x + l sin θ, l cos θ)
        self.rider.velocity = (xdot + length * math.cos(theta) * omega, -length * math.sin(theta) * omega)

    @property
    def state(self) -> FloatArray:
        """``[x, ẋ, θ, θ̇]`` read from the bodies (θ from the rider's orientation), float64."""
        return np.array([self.cart.position.x, self.cart.velocity.x, -self.rider.angle, -self.rider.angular_velocity])

    @property
    def pivot_gap(self) -> float:
        """Distance between the rider's pivot anchor and the cart's, m (0 for a perfect joint)."""
        anchor = self.rider.local_to_world((0.0, -self.params.l))
        return float((anchor - self.cart.position).length)

    @property
    def groove_offset(self) -> float:
        """Height of the cart above its groove, m (0 for a perfect joint)."""
        return float(abs(self.cart.position.y))

    def energy(self) -> float:
        """Mechanical energy ``T + U`` in J from the bodies' own velocities and heights.

        Computed from pymunk's state, not from :func:`segway_env.dynamics.energy`, so comparing the
        two checks the kinetic energy of the Lagrangian (paper Eq. 1) as well.
        """
        cart_v = self.cart.velocity
        rider_v = self.rider.velocity
        kinetic = (
            0.5 * self.cart.mass * cart_v.dot(cart_v)
            + 0.5 * self.rider.mass * rider_v.dot(rider_v)
            + 0.5 * self.rider.moment * self.rider.angular_velocity**2
        )
        return float(kinetic + self.rider.mass * self.params.g * self.rider.position.y)

    def horizontal_momentum(self) -> float:
        """Total horizontal momentum, kg·m/s (conserved when ``F = P = b = 0``)."""
        return float(self.cart.mass * self.cart.velocity.x + self.rider.mass * self.rider.velocity.x)

    def advance(self, *, force: float, push: float, dt: float, substeps: int) -> None:
        """Step the space ``substeps`` times over ``dt`` s with ``force`` (N, cart) and ``push`` (N, rider).

        Both forces are held for the whole period (zero-order hold, as the RK4 backend) and
        re-applied at every sub-step, with the friction ``−b ẋ`` of the sub-step's start.
        """
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0 s, got {dt!r}")
        check_positive_int("substeps", substeps)
        if not (math.isfinite(force) and math.isfinite(push)):
            raise ValueError(f"force and push must be finite (N), got force={force!r}, push={push!r}")
        self._log.append(("advance", force, push, dt, substeps))
        h = dt / substeps
        b = self.params.b
        for _ in range(substeps):
            self.cart.apply_force_at_world_point((force - b * self.cart.velocity.x, 0.0), self.cart.position)
            if push:
                self.rider.apply_force_at_world_point((push, 0.0), self.rider.position)
            self.space.step(h)


class SegwayRigidEnv(SegwayEnv):
    """``SegwayRigid-v0``: the task of :class:`segway_env.SegwayEnv` simulated by pymunk.

    Observation, action, reward, references, disturbances, termination and ``info`` are those of
    :class:`segway_env.SegwayEnv` (whose documentation applies unchanged); only the integration
    of one control period differs: :class:`RigidSegway` is stepped ``substeps`` times with the
    held force instead of RK4. A seed gives the same rider mass, reference, pushes and initial
    state as ``Segway-v0`` with that seed, so the two worlds can be compared episode by episode.

    Parameters
    ----------
    render_mode : {"human", "rgb_array"} or None
        As :class:`segway_env.SegwayEnv`; the frames are drawn by the same renderer.
    substeps : int, optional
        pymunk sub-steps per control period (default :data:`RIGID_SUBSTEPS`, ``h = 1 ms``).
    solver_iterations : int, optional
        pymunk constraint-solver iterations per sub-step (default :data:`SOLVER_ITERATIONS`).
    **kwargs
        Every other keyword argument of :class:`segway_env.SegwayEnv` (``params``,
        ``rider_mass_range``, ``observe``, ``reference``, ``dt``, ``max_force``, ``pushes``, …);
        an unknown one raises ``TypeError`` there.

    Examples
    --------
    >>> import gymnasium as gym
    >>> import segway_env
    >>> env = gym.make("SegwayRigid-v0")
    >>> obs, info = env.reset(seed=0, options={"reference": "step", "rider_mass": 80.0})
    >>> obs, reward, terminated, truncated, info = env.step(np.array([0.1], dtype=np.float32))
    >>> info["rider_mass"], round(info["force"], 3), bool(terminated)
    (80.0, 50.0, False)

    Version History
    ---------------
    - v0: initial release (pymunk 7, 10 sub-steps, 10 solver iterations).
    """

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        substeps: int = RIGID_SUBSTEPS,
        solver_iterations: int = SOLVER_ITERATIONS,
        **kwargs: Any,
    ) -> None:
        import_pymunk()  # fail at construction, with the install hint, not at the first step
        super().__init__(render_mode, substeps=substeps, **kwargs)
        self.solver_iterations = check_positive_int("solver_iterations", solver_iterations)
        self.world: PymunkWorld | None = None  # built by reset

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        result = super().reset(seed=seed, options=options)
        self.world = self._make_world()
        return result

    def _make_world(self) -> PymunkWorld:
        """The pymunk world of a new episode, from ``self._plant`` and ``self._state`` (set by reset)."""
        return RigidSegway(self._plant, self._state, iterations=self.solver_iterations)

    def _transition(
        self, action: float, push: float, r: float, rd: float, r1: float, rd1: float, z: FloatArray
    ) -> None:
        """One control period with pymunk instead of RK4 (overrides the base env's kernel hook).

        The force (clip, saturation, delay line), the cost terms at the period's start, the reward
        and the fall test are the kernel's formulas (:mod:`segway_env.rules`, :mod:`segway_env.cost`)
        evaluated here on floats; the fall test and the observation see the state pymunk reached.
        """
        force = float(applied_force(action, self.max_force, self._c[FORCE_LIMIT]))
        if self.actuation_delay:
            force = float(delayed(self._delay_line, self._delay_pos, force))
        x, v, th, w = self._state.tolist()
        rates = cost_rates(x, v, th, w, r, rd, force / self.max_force, self.weights.vector)
        self._advance(force, push)
        x, v, th, w = self._state.tolist()
        fell = bool(fallen(x, v, th, w, self.fall_angle, self.track_limit))
        if not np.all(np.isfinite(self._state)):
            self._state = np.nan_to_num(self._state, nan=0.0, posinf=1e6, neginf=-1e6)
        self._out[:N_COST] = rates
        self._out[REWARD] = period_reward(rates, self.dt, fell, self.fall_penalty)
        self._out[FELL], self._out[FORCE], self._out[PUSH] = float(fell), force, push
        kernel.observe_single(self._state, z, self._noise_std, r1, rd1, self._obs_high, self._obs)

    def _advance(self, force: float, push: float) -> None:
        """Advance ``self._state`` by one control period with pymunk."""
        if self.world is None:
            raise RuntimeError("call reset() before step(): the pymunk world is built by reset")
        if self.world.rider_mass != self._plant.m:  # a MassStep took effect this period
            self.world.rider_mass = self._plant.m
        self.world.advance(force=force, push=push, dt=self.dt, substeps=self.substeps)
        self._state = self.world.state
