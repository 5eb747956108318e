"""The compiled kernel against the numpy reference: segway_rhs-based RK4, the cost terms, the references."""

from __future__ import annotations

import numpy as np
import pytest

from segway_env import CostWeights, SegwayParams, kernel
from segway_env.dynamics import rk4_step
from segway_env.references import MixtureReference, sample_mixtures


@pytest.mark.parametrize("substeps", [1, 3])
def test_kernel_rk4_matches_segway_rhs_rk4(substeps: int) -> None:
    """2000 random states, rider masses, forces and pushes: the kernel's RK4 == rk4_step(segway_rhs) to 1e-12."""
    rng = np.random.default_rng(0)
    n = 2000
    states = rng.uniform([-5, -5, -1.5, -10], [5, 5, 1.5, 10], size=(n, 4))
    masses = rng.uniform(30.0, 200.0, size=n)
    forces = rng.uniform(-800.0, 800.0, size=n)
    pushes = rng.uniform(-200.0, 200.0, size=n)
    p = SegwayParams()
    pvec = np.array([p.M, p.m, p.b, p.l, p.I, p.g])
    mapping = {"M": p.M, "m": masses, "b": p.b, "l": p.l, "I": p.I, "g": p.g}
    expected = rk4_step(states, np.stack([forces, pushes], axis=1), 0.01, mapping, substeps)
    got = np.array(
        [kernel.rk4_row(*states[i], forces[i], pushes[i], 0.01, substeps, masses[i], pvec) for i in range(n)]
    )
    scale = np.maximum(1.0, np.abs(expected))
    assert np.max(np.abs(got - expected) / scale) < 1e-12


def test_step_row_cost_reward_and_fall_match_their_definitions() -> None:
    """Cost terms == CostWeights.terms at the period's start; reward = -dt * sum; the fall test and its penalty."""
    w = CostWeights()
    c = kernel.constants(0.01, 1, 500.0, 0.6, 5.0, 100.0, w)
    p = SegwayParams()
    pvec = np.array([p.M, p.m, p.b, p.l, p.I, p.g])
    rng = np.random.default_rng(1)
    for _ in range(200):
        s = rng.uniform(-0.5, 0.5, size=4)
        force, r, rd = rng.uniform(-500, 500), rng.uniform(-1, 1), rng.uniform(-1, 1)
        x, _v, th, _om, c0, c1, c2, c3, c4, reward, fell = kernel.step_row(*s, force, 0.0, r, rd, 90.0, c, pvec)
        terms = w.terms(s, r, rd, force / 500.0)
        assert [c0, c1, c2, c3, c4] == [float(terms[k]) for k in terms]
        expected_fell = abs(th) > 0.6 or abs(x) > 5.0
        assert fell == expected_fell
        assert reward == pytest.approx(-0.01 * sum(float(v) for v in terms.values()) - (100.0 if fell else 0.0))
    # a rider far beyond the fall angle falls and pays the penalty
    *_, reward, fell = kernel.step_row(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 90.0, c, pvec)
    assert fell and reward < -100.0


def test_kernel_mixture_matches_the_reference_object() -> None:
    """mixture_at (the kernel's random reference) == MixtureReference.__call__ to rounding, on 5 random draws."""
    mix, counts = sample_mixtures(np.random.default_rng(3), 5, horizon=10.0)
    times = np.linspace(0.0, 12.0, 1201)
    for i in range(5):
        ref = MixtureReference.from_array(mix[i], int(counts[i]))
        r, rd = kernel.mixture_table(times, ref.as_array(), len(ref.starts))
        r_ref, rd_ref = ref(times)
        np.testing.assert_allclose(r, r_ref, rtol=0, atol=1e-14)
        np.testing.assert_allclose(rd, rd_ref, rtol=0, atol=1e-14)


def test_compile_time_is_measured_once() -> None:
    first = kernel.warm_up()
    assert kernel.compile_seconds == first and first > 0.0
    assert kernel.warm_up() == first


def test_missing_numba_names_the_install_command() -> None:
    import subprocess
    import sys

    code = "import sys; sys.modules['numba'] = None\ntry:\n    import segway_env\nexcept ImportError as exc:\n    print(exc)\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert 'needs numba for its compiled step kernel; install it with pip install "numba>=0.60,<0.70"' in out.stdout
