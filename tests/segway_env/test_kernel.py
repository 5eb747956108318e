"""The compiled kernel against numpy's evaluation of the same formulas: RK4, cost, fall test, references, sincos."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from segway_env import CostWeights, SegwayParams, kernel, kernel_rows, layout
from segway_env.config import EnvConfig
from segway_env.cost import COST_TERMS, cost_rates, period_reward
from segway_env.dynamics import rk4_step
from segway_env.mixture_batches import sample_mixtures
from segway_env.references import MixtureReference
from segway_env.rules import applied_force, fallen
from segway_env.trig import sincos


def _step(config: EnvConfig, s: np.ndarray, action: float, push: float, r: float, rd: float, mass: float):  # type: ignore[no-untyped-def]
    """One step_single call: (next state, outputs)."""
    state, out = s.copy(), np.zeros(len(layout.OUTPUTS))
    obs, z, std = np.zeros(6, dtype=np.float32), np.zeros(4), np.zeros(4)
    c = layout.constants(config)
    kernel.step_single(action, state, push, r, rd, 0.0, 0.0, mass, c, np.zeros(0), 0, z, std, config.obs_high, out, obs)
    return state, out


@pytest.mark.parametrize("substeps", [1, 3])
def test_kernel_step_is_numpys_rk4_bit_for_bit(substeps: int) -> None:
    """300 random states, masses, forces and pushes: step_single's state == rk4_step (numpy, the same rk4_stages)."""
    rng = np.random.default_rng(0)
    config = EnvConfig(substeps=substeps, fall_angle=1.5, track_limit=10.0)
    p = SegwayParams()
    for _ in range(300):
        s = rng.uniform([-5, -5, -1.4, -10], [5, 5, 1.4, 10])
        action, push, mass = rng.uniform(-1.2, 1.2), rng.uniform(-200, 200), rng.uniform(30.0, 200.0)
        state, out = _step(config, s, action, push, 0.0, 0.0, mass)
        mapping = {"M": p.M, "m": mass, "b": p.b, "l": p.l, "I": p.I, "g": p.g}
        expected = rk4_step(s, [out[layout.FORCE], push], 0.01, mapping, substeps)
        assert np.array_equal(state, expected)
        assert out[layout.FORCE] == applied_force(action, 500.0, np.inf) and out[layout.PUSH] == push


def test_step_cost_reward_and_fall_are_the_formulas_of_numpy() -> None:
    """Cost terms == CostWeights.terms at the period's start, reward == period_reward, fall == fallen: exactly."""
    w = CostWeights(position=2.0, effort=3.0)
    config = EnvConfig(weights=w, force_limit=300.0)
    rng = np.random.default_rng(1)
    falls = 0
    for _ in range(300):
        s = rng.uniform(-0.7, 0.7, size=4)
        action, r, rd = rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)
        state, out = _step(config, s, action, 0.0, r, rd, 90.0)
        force = out[layout.FORCE]
        assert force == applied_force(action, 500.0, 300.0)
        terms = w.terms(s, r, rd, force / 500.0)
        assert out[: layout.N_COST].tolist() == [float(terms[k]) for k in COST_TERMS]
        fell = bool(fallen(*state, 0.6, 5.0))
        assert out[layout.FELL] == float(fell)
        assert out[layout.REWARD] == period_reward(tuple(terms.values()), 0.01, fell, 100.0)
        falls += fell
    assert 0 < falls < 300


def test_fall_test_and_the_finite_state() -> None:
    """Beyond the fall angle or the track, and any NaN or inf component, is a fall."""
    assert not fallen(0.0, 0.0, 0.59, 0.0, 0.6, 5.0)
    for state in ([0.0, 0.0, 0.61, 0.0], [5.1, 0.0, 0.0, 0.0], [0.0, np.nan, 0.0, 0.0], [0.0, 0.0, 0.0, -np.inf]):
        assert fallen(*state, 0.6, 5.0)
    got = fallen(np.array([0.0, 6.0]), np.zeros(2), np.zeros(2), np.array([np.nan, 0.0]), 0.6, 5.0)
    assert got.tolist() == [True, True]
    out = _step(EnvConfig(), np.array([0.0, 0.0, 1.0, 0.0]), 0.0, 0.0, 0.0, 0.0, 90.0)[1]
    assert out[layout.FELL] == 1.0 and out[layout.REWARD] < -100.0


def test_mixture_table_is_the_reference_object_bit_for_bit() -> None:
    """The kernel's random reference == MixtureReference.__call__ (both mixture_value), on 5 random draws."""
    mix, counts = sample_mixtures(np.random.default_rng(3), 5, horizon=10.0)
    times = np.linspace(0.0, 12.0, 1201)
    for i in range(5):
        ref = MixtureReference.from_array(mix[i], int(counts[i]))
        r, rd = kernel.mixture_table(times, ref.as_array(), len(ref.starts))
        r_ref, rd_ref = ref(times)
        assert np.array_equal(r, r_ref) and np.array_equal(rd, rd_ref)


def test_sincos_is_within_one_ulp_and_the_same_compiled() -> None:
    """sincos vs numpy's sin/cos on 3e5 angles up to 1e4 rad: <= 1 ulp; numba's floats == numpy's arrays."""
    rng = np.random.default_rng(4)
    x = np.concatenate([rng.uniform(-1, 1, 100_000), rng.uniform(-10, 10, 100_000), rng.uniform(-1e4, 1e4, 100_000)])
    s, c = sincos(x)
    for got, ref in ((s, np.sin(x)), (c, np.cos(x))):
        assert np.max(np.abs(got - ref) / np.spacing(np.abs(ref))) <= 1.0
    compiled = numba.njit(lambda v: sincos(v))
    for v in x[::997]:
        assert compiled(v) == (s[x == v][0], c[x == v][0])
    assert sincos(0.0) == (0.0, 1.0)


def test_cost_rates_follow_the_weights_fields() -> None:
    """COST_TERMS are CostWeights' fields; cost_rates returns one term per field, each scaled by its weight."""
    assert COST_TERMS == ("position", "velocity", "tilt", "tilt_rate", "effort")
    w = CostWeights(1.0, 2.0, 3.0, 4.0, 5.0)
    assert cost_rates(1.5, 1.0, 1.0, 1.0, 0.5, 0.0, 1.0, w.vector) == (1.0, 2.0, 3.0, 4.0, 5.0)
    assert layout.CONSTANTS[layout.WEIGHTS :] == tuple(f"weight_{t}" for t in COST_TERMS)
    assert layout.OUTPUTS[: layout.N_COST] == COST_TERMS


def test_compile_time_is_measured_once() -> None:
    first = kernel_rows.warm_up()
    assert kernel_rows.compile_seconds == first and first > 0.0
    assert kernel_rows.warm_up() == first


def test_missing_numba_names_the_install_command() -> None:
    import subprocess
    import sys

    code = "import sys; sys.modules['numba'] = None\ntry:\n    import segway_env\nexcept ImportError as exc:\n    print(exc)\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert 'needs numba for its compiled step kernel; install it with pip install "numba>=0.60,<0.70"' in out.stdout


def test_serial_and_parallel_kernels_have_cache_entries_of_their_own() -> None:
    """numba names cache entries by qualified name and line: the two step kernels must not share one."""
    from segway_env import kernel_rows

    names = {d.py_func.__qualname__ for d in (kernel_rows.step_rows, kernel_rows.step_rows_serial)}
    assert len(names) == 2 and kernel_rows.step_rows.targetoptions.get("parallel") is True
    assert "parallel" not in kernel_rows.step_rows_serial.targetoptions
