"""Cross-check of the hand-derived Lagrangian model against pymunk bodies and joints.

Stated tolerances (measured values in ``docs/rigid_body.md``; about 2.5× the worst measured):

- open loop, the same held forces and pushes from the same states, horizon 0.3 s (the rider
  falls past 0.6 rad soon after), |Δx| ≤ 5 mm, |Δẋ| ≤ 8 mm/s, |Δθ| ≤ 3 mrad, |Δθ̇| ≤ 4 mrad/s;
- closed loop, the same LQR in both worlds on a 1 m step, horizon 10 s,
  |Δx| ≤ 1 mm, |Δẋ| ≤ 4 mm/s, |Δθ| ≤ 0.3 mrad, |Δθ̇| ≤ 2 mrad/s;
- the difference is first order in pymunk's sub-step (halves when ``h`` halves), i.e. it is
  the semi-implicit Euler solver's error, not a difference of the physics.
"""

from __future__ import annotations

import dataclasses
import math

import control as ct
import numpy as np
import pytest

from segway_env import CostWeights, SegwayParams
from segway_env.dynamics import energy, linearize, rk4_step
from segway_env.rigid import RIGID_SUBSTEPS, RigidSegway
from segway_env.terrain import Terrain
from segway_env.wheeled import WHEELED_SOLVER_ITERATIONS, WHEELED_SUBSTEPS, WheeledSegway, WheelParams

pytest.importorskip("pymunk")

DT = 0.01
OPEN_LOOP_HORIZON = 0.3  # s
OPEN_LOOP_TOL = np.array([5e-3, 8e-3, 3e-3, 4e-3])
CLOSED_LOOP_HORIZON = 10.0  # s
CLOSED_LOOP_TOL = np.array([1e-3, 4e-3, 3e-4, 2e-3])
RK4_SUBSTEPS = 2  # the reference: RK4 at h = 5 ms, its error is below 1e-7 here


def _lqr(params: SegwayParams) -> np.ndarray:
    weights = CostWeights()
    A, B = linearize(params)
    K, _, _ = ct.lqr(A, B, weights.state_matrix, weights.input_matrix(500.0))
    return np.asarray(K)[0]


def _closed_loop_error(substeps: int, params: SegwayParams | None = None) -> np.ndarray:
    """Largest |pymunk − RK4| per state over 10 s, each world closing its own LQR loop on r = 1 m."""
    p = params or SegwayParams()
    gain = _lqr(SegwayParams())
    target = np.array([1.0, 0.0, 0.0, 0.0])

    def control(s: np.ndarray) -> float:
        return float(np.clip(-gain @ (s - target), -500.0, 500.0))

    s0 = np.array([0.0, 0.0, 0.05, 0.0])
    world, s = RigidSegway(p, s0), s0.copy()
    worst = np.zeros(4)
    for _ in range(round(CLOSED_LOOP_HORIZON / DT)):
        world.advance(force=control(world.state), push=0.0, dt=DT, substeps=substeps)
        s = rk4_step(s, control(s), DT, p, RK4_SUBSTEPS)
        worst = np.maximum(worst, np.abs(world.state - s))
    return worst


def _open_loop_worst(model_overrides: dict[str, float]) -> np.ndarray:
    """Largest |pymunk − RK4| over 12 random open-loop runs; RK4 on the plant with ``model_overrides``."""
    rng = np.random.default_rng(2026)
    p = SegwayParams()
    worst = np.zeros(4)
    for _ in range(12):
        s0 = rng.uniform(-0.1, 0.1, size=4)
        mass = float(rng.uniform(60.0, 140.0))
        plant = p.with_rider_mass(mass)
        model = {**dataclasses.asdict(plant), **model_overrides}
        forces = rng.uniform(-500.0, 500.0, size=round(OPEN_LOOP_HORIZON / DT))
        pushes = rng.uniform(-100.0, 100.0, size=forces.size)
        world, s = RigidSegway(plant, s0), s0.copy()
        for force, push in zip(forces, pushes, strict=True):
            world.advance(force=float(force), push=float(push), dt=DT, substeps=RIGID_SUBSTEPS)
            s = rk4_step(s, (force, push), DT, model, RK4_SUBSTEPS)
        worst = np.maximum(worst, np.abs(world.state - s))
        assert abs(world.state[2] - s0[2]) > 0.02  # the forces did move the rider: the check is not trivial
    return worst


def test_open_loop_same_states_and_forces_agree_within_tolerance() -> None:
    worst = _open_loop_worst({})
    assert np.all(worst <= OPEN_LOOP_TOL), f"open-loop difference {worst} exceeds {OPEN_LOOP_TOL}"


@pytest.mark.parametrize(
    ("erratum", "overrides"),
    [("2: +mgl sin θ, the hanging pendulum", {"g": -9.8}), ("1: Eq. 3 without ½Iθ̇²", {"I": 0.0})],
)
def test_the_cross_check_would_catch_the_papers_errata(erratum: str, overrides: dict[str, float]) -> None:
    """The same open-loop check against the paper's uncorrected equations fails by a wide margin."""
    worst = _open_loop_worst(overrides)
    assert worst[0] > 5 * OPEN_LOOP_TOL[0] and worst[2] > 5 * OPEN_LOOP_TOL[2], (erratum, worst)


def test_closed_loop_lqr_trajectories_agree_over_ten_seconds() -> None:
    worst = _closed_loop_error(RIGID_SUBSTEPS)
    assert np.all(worst <= CLOSED_LOOP_TOL), f"closed-loop difference {worst} exceeds {CLOSED_LOOP_TOL}"


def test_the_difference_is_first_order_solver_error() -> None:
    """Halving pymunk's sub-step halves the difference: both worlds converge to the same motion."""
    coarse, fine = _closed_loop_error(5), _closed_loop_error(10)
    ratio = coarse / fine
    assert np.all((ratio > 1.6) & (ratio < 2.5)), f"error ratios {ratio} are not those of a first-order method"


def test_a_push_at_the_rider_acts_the_same_in_both_worlds() -> None:
    p = SegwayParams()
    s0 = np.zeros(4)
    world, s = RigidSegway(p, s0), s0.copy()
    for k in range(25):
        push = 150.0 if k < 10 else 0.0
        world.advance(force=0.0, push=push, dt=DT, substeps=RIGID_SUBSTEPS)
        s = rk4_step(s, (0.0, push), DT, p, RK4_SUBSTEPS)
    assert s[2] > 0.02  # the push tipped the rider forward
    np.testing.assert_allclose(world.state, s, atol=1e-3)


def test_the_joints_keep_the_rider_on_the_platform() -> None:
    """The pivot and the groove hold to 0.05 mm while balancing under pushes, to 5 mm in a wild swing."""
    p = SegwayParams()
    gain = _lqr(p)
    rng = np.random.default_rng(7)
    world = RigidSegway(p, [0.0, 0.0, 0.1, 0.0])
    gap, groove = 0.0, 0.0
    for _ in range(500):
        force = float(np.clip(-gain @ world.state, -500.0, 500.0))
        world.advance(force=force, push=float(rng.uniform(-150.0, 150.0)), dt=DT, substeps=RIGID_SUBSTEPS)
        gap, groove = max(gap, world.pivot_gap), max(groove, world.groove_offset)
    assert abs(world.state[2]) < 0.1  # still balancing
    assert gap < 5e-5 and groove < 5e-5
    swing = RigidSegway(SegwayParams(b=0.0), [0.0, 0.0, math.pi - 1.0, 0.0])
    worst = 0.0
    for _ in range(1000):
        swing.advance(force=0.0, push=0.0, dt=DT, substeps=RIGID_SUBSTEPS)
        worst = max(worst, swing.pivot_gap)
    assert worst < 5e-3


def test_both_energy_formulas_agree_on_the_same_state() -> None:
    """pymunk's ½Mv² + ½m|v_r|² + ½Iω² + mgy equals paper Eq. 1–2's T + U: the kinetic energy checks out."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        s = rng.uniform([-2, -2, -1, -3], [2, 2, 1, 3])
        p = SegwayParams(m=float(rng.uniform(40, 160)))
        assert RigidSegway(p, s).energy() == pytest.approx(energy(s, p), rel=1e-12, abs=1e-9)


def test_energy_drift_rk4_conserves_pymunk_dissipates_first_order() -> None:
    """Free swing without friction (b = F = P = 0), 10 s: RK4 holds the energy; pymunk loses it at O(h)."""
    p = SegwayParams(b=0.0)
    s0 = np.array([0.0, 0.0, math.pi - 1.0, 0.0])  # a 1 rad swing about the hanging position
    e0 = energy(s0, p)
    s = s0.copy()
    for _ in range(1000):
        s = rk4_step(s, 0.0, DT, p, 10)
    assert abs(energy(s, p) - e0) < 1e-4  # J, of a 766 J swing, at h = 1 ms
    losses = {}
    for substeps in (10, 20):
        world = RigidSegway(p, s0)
        momentum = world.horizontal_momentum()
        for _ in range(1000):
            world.advance(force=0.0, push=0.0, dt=DT, substeps=substeps)
        losses[substeps] = e0 - world.energy()
        assert world.horizontal_momentum() == pytest.approx(momentum, abs=1e-9)  # no horizontal force
    assert losses[10] > 0 and losses[20] > 0  # dissipation, never gain
    assert 1.6 < losses[10] / losses[20] < 2.4  # first order in h
    assert losses[10] < 0.25 * (e0 - energy([0.0, 0.0, math.pi, 0.0], p))


def test_wheeled_world_on_flat_ground_is_the_cart_model_with_the_wheel_inertia() -> None:
    """Rolling without slip, the wheel adds J/R² to the translating mass; otherwise the physics is the cart's."""
    p, wheel = SegwayParams(), WheelParams()
    equivalent = dataclasses.replace(p, M=p.M + wheel.moment / wheel.radius**2)
    gain = _lqr(p)
    target = np.array([1.0, 0.0, 0.0, 0.0])

    def control(s: np.ndarray) -> float:
        return float(np.clip(-gain @ (s - target), -500.0, 500.0))

    s0 = np.array([0.0, 0.0, 0.05, 0.0])
    ground = Terrain().profile(np.random.default_rng(0))
    world = WheeledSegway(p, wheel, ground, s0, iterations=WHEELED_SOLVER_ITERATIONS)
    s_eq, s_nom = s0.copy(), s0.copy()
    worst_eq, worst_nom = np.zeros(4), np.zeros(4)
    for _ in range(1000):
        world.advance(force=control(world.state), push=0.0, dt=DT, substeps=WHEELED_SUBSTEPS)
        s_eq = rk4_step(s_eq, control(s_eq), DT, equivalent, RK4_SUBSTEPS)
        s_nom = rk4_step(s_nom, control(s_nom), DT, p, RK4_SUBSTEPS)
        worst_eq = np.maximum(worst_eq, np.abs(world.state - s_eq))
        worst_nom = np.maximum(worst_nom, np.abs(world.state - s_nom))
        assert abs(world.slip_speed) < 1e-3 and abs(world.clearance) < 1e-4
    assert np.all(worst_eq <= np.array([2e-3, 1e-2, 1e-3, 5e-3])), worst_eq
    assert np.all(worst_nom > 2.0 * worst_eq)  # the wheel's inertia is what the plain cart model misses
