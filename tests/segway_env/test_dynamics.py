"""The equations of motion checked against independent references.

Finite differences, python-control's numerical linearisation, the energy balance, mirror symmetry,
RK4's convergence order against scipy's DOP853, Table 1's facts (docs/model.md) and the paper's
Eqs. 17 and 19 rebuilt from the parameter set of errata item 4 in docs/model.md §6.
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from segway_env import SegwayParams
from segway_env.dynamics import OUTPUT_MATRIX, energy, linearize, rk4_step, segway_rhs

RNG = np.random.default_rng(20261213)


def test_upright_is_a_fixed_point_anywhere_on_the_track() -> None:
    for x in (-3.0, 0.0, 2.5):
        np.testing.assert_array_equal(segway_rhs(0.0, [x, 0.0, 0.0, 0.0], 0.0), np.zeros(4))


def test_hanging_position_is_also_an_equilibrium_and_gravity_destabilises_upright() -> None:
    np.testing.assert_allclose(segway_rhs(0.0, [0.0, 0.0, np.pi, 0.0], 0.0), 0.0, atol=1e-12)
    # θ > 0 (leaning forward) must accelerate the tilt further forward: the upright is unstable.
    assert segway_rhs(0.0, [0.0, 0.0, 0.1, 0.0], 0.0)[3] > 0.0


def test_forward_force_accelerates_cart_forward_and_tilts_rider_back() -> None:
    d = segway_rhs(0.0, np.zeros(4), 100.0)
    assert d[1] > 0.0 and d[3] < 0.0


def test_batch_equals_rows_and_accepts_per_row_mass() -> None:
    states = RNG.normal(size=(7, 4))
    forces = RNG.normal(scale=100.0, size=7)
    pushes = RNG.normal(scale=50.0, size=7)
    masses = RNG.uniform(40.0, 160.0, size=7)
    batch = segway_rhs(0.0, states, np.stack([forces, pushes], axis=1), {"m": masses})
    for i in range(7):
        row = segway_rhs(0.0, states[i], [forces[i], pushes[i]], SegwayParams(m=float(masses[i])))
        np.testing.assert_allclose(batch[i], row, rtol=1e-14, atol=1e-14)


def test_bad_shapes_and_keys_rejected() -> None:
    with pytest.raises(ValueError, match=r"x must have shape \(4,\) or \(n, 4\)"):
        segway_rhs(0.0, np.zeros(3), 0.0)
    with pytest.raises(ValueError, match=r"u must hold \[F\] or \[F, P\]"):
        segway_rhs(0.0, np.zeros(4), np.zeros(3))
    with pytest.raises(ValueError, match="unknown keys"):
        segway_rhs(0.0, np.zeros(4), 0.0, {"mass": 3.0})
    with pytest.raises(ValueError, match="substeps must be an integer >= 1"):
        rk4_step(np.zeros(4), 0.0, 0.01, substeps=0)


def test_mirror_symmetry() -> None:
    flip = np.array([-1.0, -1.0, -1.0, -1.0])
    for _ in range(20):
        s = RNG.normal(size=4)
        f, p = RNG.normal(scale=100.0, size=2)
        np.testing.assert_allclose(segway_rhs(0.0, flip * s, [-f, -p]), flip * segway_rhs(0.0, s, [f, p]), atol=1e-12)


def _energy_rate_fd(s: np.ndarray, u: tuple[float, float], params: SegwayParams) -> float:
    """dE/dt along the flow, ∇E · f(s), with central differences of E."""
    f = segway_rhs(0.0, s, u, params)
    h = 1e-6
    grad = np.array([(energy(s + h * e, params) - energy(s - h * e, params)) / (2 * h) for e in np.eye(4)])
    return float(grad @ f)


def test_power_balance_pointwise() -> None:
    """dE/dt = F ẋ − b ẋ² + P (ẋ + l θ̇ cos θ): holds only for the correct Lagrangian equations."""
    params = SegwayParams(b=0.8)
    for _ in range(25):
        s = RNG.normal(size=4) * [1.0, 1.0, 0.8, 2.0]
        force, push = RNG.normal(scale=100.0, size=2)
        expected = force * s[1] - params.b * s[1] ** 2 + push * (s[1] + params.l * s[3] * np.cos(s[2]))
        assert _energy_rate_fd(s, (force, push), params) == pytest.approx(expected, rel=1e-6, abs=1e-5)


def _worst_energy_drift(dt: float) -> float:
    params = SegwayParams(b=0.0)
    s = np.array([0.0, 0.5, 0.4, -1.0])  # falls to nearly horizontal (θ ≈ 2.97 rad) within 1 s
    e0 = energy(s, params)
    worst = 0.0
    for _ in range(round(1.0 / dt)):
        s = rk4_step(s, 0.0, dt, params)
        worst = max(worst, abs(energy(s, params) - e0) / abs(e0))
    return worst


def test_energy_conserved_without_friction_and_force() -> None:
    """b = 0, F = 0: relative drift < 5e-8 over 1 s of a whole fall at dt = 1 ms (measured 2.5e-8),
    and it shrinks with RK4's order when dt halves (measured ratio 16.3)."""
    coarse, fine = _worst_energy_drift(1e-3), _worst_energy_drift(5e-4)
    assert coarse < 5e-8
    assert coarse / fine > 12.0


def test_energy_decreases_by_exactly_the_friction_work() -> None:
    """With F = 0, E(T) − E(0) = −∫ b ẋ² dt (Simpson's rule on the RK4 samples; both within 2e-7)."""
    params = SegwayParams(b=5.0)
    dt, n = 1e-3, 1000
    s = np.array([0.0, 1.0, 0.2, 0.5])
    traj = [s]
    for _ in range(n):
        traj.append(rk4_step(traj[-1], 0.0, dt, params))
    xs = np.array(traj)
    power = params.b * xs[:, 1] ** 2
    work = dt / 3 * (power[0] + power[-1] + 4 * power[1:-1:2].sum() + 2 * power[2:-1:2].sum())
    loss = energy(xs[0], params) - energy(xs[-1], params)
    assert work > 1.0  # the check is not vacuous
    assert loss == pytest.approx(work, rel=2e-7)


def _reference_solution(s0: np.ndarray, force: float, t_end: float) -> np.ndarray:
    sol = solve_ivp(lambda t, y: segway_rhs(t, y, force), (0.0, t_end), s0, method="DOP853", rtol=1e-13, atol=1e-13)
    return np.asarray(sol.y[:, -1])


def test_rk4_is_fourth_order() -> None:
    """Halving dt divides the global error at t = 0.5 s by ~16 (between 14 and 18)."""
    s0, force, t_end = np.array([0.0, 0.0, 0.1, 0.0]), 20.0, 0.5
    exact = _reference_solution(s0, force, t_end)
    errors = []
    for n in (25, 50, 100):
        s = s0
        for _ in range(n):
            s = rk4_step(s, force, t_end / n)
        errors.append(np.linalg.norm(s - exact))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(14.0 < r < 18.0 for r in ratios), (errors, ratios)


def test_substeps_equal_smaller_steps() -> None:
    s = np.array([0.1, 0.0, 0.05, 0.0])
    one = rk4_step(s, 10.0, 0.01, substeps=4)
    four = s
    for _ in range(4):
        four = rk4_step(four, 10.0, 0.0025)
    np.testing.assert_allclose(one, four, rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize("mass", [40.0, 100.0, 160.0])
def test_linearize_equals_finite_differences(mass: float) -> None:
    params = SegwayParams(m=mass)
    A, B = linearize(params)
    h = 1e-6
    A_fd = np.column_stack(
        [(segway_rhs(0.0, h * e, 0.0, params) - segway_rhs(0.0, -h * e, 0.0, params)) / (2 * h) for e in np.eye(4)]
    )
    B_fd = (segway_rhs(0.0, np.zeros(4), h, params) - segway_rhs(0.0, np.zeros(4), -h, params)) / (2 * h)
    np.testing.assert_allclose(A, A_fd, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(B[:, 0], B_fd, rtol=1e-7, atol=1e-9)


def test_linearize_equals_python_control() -> None:
    params = SegwayParams(m=85.0, b=0.4)
    sys = ct.nlsys(
        segway_rhs, None, states=4, inputs=1, outputs=4, params={k: getattr(params, k) for k in "M m b l I g".split()}
    )
    lin = ct.linearize(sys, np.zeros(4), np.zeros(1))
    A, B = linearize(params)
    np.testing.assert_allclose(lin.A, A, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(lin.B, B, rtol=1e-5, atol=1e-7)


def test_table1_facts_design_section3() -> None:
    A, B = linearize()
    eig = np.sort(np.linalg.eigvals(A).real)
    np.testing.assert_allclose(eig, [-7.6197, -0.00227, 0.0, 7.5990], atol=5e-5)
    np.testing.assert_allclose(B[:, 0], [0.0, 0.092101, 0.0, -0.053712], atol=5e-7)
    assert np.linalg.matrix_rank(ct.ctrb(A, B)) == 4
    assert np.linalg.matrix_rank(ct.obsv(A, OUTPUT_MATRIX)) == 4


def test_paper_eqs_17_and_19_from_errata_item_4() -> None:
    """M = 30, m = 50, b = 0.22 with θ positive the other way reproduce Eqs. 17 and 19 digit for digit."""
    A, B = linearize(SegwayParams(M=30.0, m=50.0, b=0.22))
    flip = np.diag([1.0, 1.0, -1.0, -1.0])
    A_p, B_p = flip @ A @ flip, flip @ B
    eq17 = np.array(
        [
            [0, 0.0324, -0.0002, 0.2926],
            [0.0324, -0.0002, 0.2926, -0.0042],
            [0, 0.0187, -0.0001, 0.2754],
            [0.0187, -0.0001, 0.2754, -0.0032],
        ]
    )
    eq19 = np.array(
        [
            [1, 0, 0, 0],
            [0, 0, 1, 0],
            [0, 1, 0, 0],
            [0, 0, 0, 1],
            [0, -0.0071, 15.6130, 0],
            [0, -0.0041, 14.6946, 0],
            [0, 0.0001, -0.1113, 15.6130],
            [0, 0, -0.0644, 14.6946],
        ]
    )
    np.testing.assert_allclose(np.round(ct.ctrb(A_p, B_p), 4), eq17, atol=1e-12)
    np.testing.assert_allclose(np.round(ct.obsv(A_p, OUTPUT_MATRIX), 4), eq19, atol=1e-12)
    # ... and Table 1 does not: the paper's B2 = 0.0324 is not Table 1's 0.0921.
    assert linearize()[1][1, 0] == pytest.approx(0.0921, abs=1e-4)


def test_energy_batch_and_scalar() -> None:
    states = RNG.normal(size=(5, 4))
    batch = energy(states)
    assert isinstance(batch, np.ndarray) and batch.shape == (5,)
    assert [energy(s) for s in states] == pytest.approx(list(batch))
    assert isinstance(energy(states[0]), float)
    # At rest upright the energy is the potential m g l.
    assert energy(np.zeros(4)) == pytest.approx(100 * 9.8 * 1.7)
