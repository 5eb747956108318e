"""Reference signals: values, rates (against finite differences), determinism, validation."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from segway_env.references import (
    MixtureReference,
    ShiftedReference,
    SineReference,
    SquareReference,
    StepReference,
    make_reference,
)


def test_step() -> None:
    ref = StepReference(amplitude=2.0, time=1.0)
    assert ref(0.5) == (0.0, 0.0)
    assert ref(1.0) == (2.0, 0.0)
    r, rdot = ref(np.array([0.0, 2.0]))
    np.testing.assert_array_equal(r, [0.0, 2.0])
    np.testing.assert_array_equal(rdot, [0.0, 0.0])


def test_square_is_the_papers_pulse_train() -> None:
    ref = SquareReference(amplitude=1.0, period=4.0, duty=0.25)
    t = np.array([0.0, 0.9, 1.0, 3.9, 4.0, 4.5])
    np.testing.assert_array_equal(ref(t)[0], [1.0, 1.0, 0.0, 0.0, 1.0, 1.0])
    with pytest.raises(ValueError, match=r"SquareReference\.duty must lie in \(0, 1\), got 1.5"):
        SquareReference(duty=1.5)


@pytest.mark.parametrize(
    "ref",
    [
        SineReference(amplitude=0.7, omega=2.0, phase=0.3, offset=0.1),
        MixtureReference.sample(np.random.default_rng(3)),
    ],
)
def test_rate_is_the_derivative(ref: object) -> None:
    t = np.linspace(0.05, 9.95, 400)
    h = 1e-6
    _, rdot = ref(t)  # type: ignore[operator]
    fd = (ref(t + h)[0] - ref(t - h)[0]) / (2 * h)  # type: ignore[operator]
    # Away from segment boundaries of the mixture the rate equals the derivative.
    smooth = np.abs(fd - rdot) < 1e-3
    assert smooth.mean() > 0.97
    np.testing.assert_allclose(fd[smooth], rdot[smooth], atol=1e-5)


def test_mixture_is_seeded_and_deterministic() -> None:
    a = MixtureReference.sample(np.random.default_rng(7), horizon=10.0)
    b = MixtureReference.sample(np.random.default_rng(7), horizon=10.0)
    c = MixtureReference.sample(np.random.default_rng(8), horizon=10.0)
    assert a == b and a != c
    t = np.linspace(0, 10, 101)
    np.testing.assert_array_equal(a(t)[0], b(t)[0])
    assert a.starts[0] == 0.0 and a.starts[-1] < 10.0
    assert pickle.loads(pickle.dumps(a)) == a
    assert np.all(np.abs(a(t)[0]) <= 1.5 + 0.75)


def test_shifted_reference_moves_the_level_and_keeps_the_rate() -> None:
    base = SineReference(amplitude=0.5, omega=2.0, phase=0.1)
    ref = ShiftedReference(base, -1.25)
    t = np.linspace(0.0, 5.0, 11)
    np.testing.assert_allclose(ref(t)[0], base(t)[0] - 1.25, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(ref(t)[1], base(t)[1])
    r, rdot = ref(0.3)
    assert isinstance(r, float) and isinstance(rdot, float)
    assert ShiftedReference(base, -1.25) == ref and hash(ShiftedReference(base, -1.25)) == hash(ref)
    with pytest.raises(ValueError, match=r"ShiftedReference\.offset must be finite, got nan"):
        ShiftedReference(base, float("nan"))
    with pytest.raises(TypeError, match=r"ShiftedReference\.base must be a reference"):
        ShiftedReference(1.0, 0.5)  # type: ignore[arg-type]


def test_scalar_in_scalar_out() -> None:
    r, rdot = SineReference()(0.25)
    assert isinstance(r, float) and isinstance(rdot, float)


def test_make_reference() -> None:
    rng = np.random.default_rng(0)
    assert make_reference("step", rng) == StepReference()
    assert isinstance(make_reference("random", rng), MixtureReference)
    custom = SineReference(omega=3.0)
    assert make_reference(custom, rng) is custom
    with pytest.raises(ValueError, match=r"reference must be one of .* got 'ramp'"):
        make_reference("ramp", rng)
    with pytest.raises(TypeError, match="reference must be one of"):
        make_reference(3, rng)  # type: ignore[arg-type]


def test_validation() -> None:
    with pytest.raises(ValueError, match=r"SineReference\.omega must be > 0"):
        SineReference(omega=0.0)
    with pytest.raises(ValueError, match=r"StepReference\.amplitude must be finite"):
        StepReference(amplitude=float("nan"))
    with pytest.raises(ValueError, match="starts must begin at 0 and increase"):
        MixtureReference((0.0, 0.0), (0.0, 1.0), (0.0, 0.0), (1.0, 1.0))


def test_batched_mixtures_keep_the_draw_order_of_five_uniform_calls() -> None:
    """k > 1: levels, coin flips, amplitudes, omegas, lengths, each one (k, S) block, as five Generator calls draw them."""
    from segway_env.mixture_batches import sample_mixtures

    k, cols = 40, 5
    mix, counts = sample_mixtures(np.random.default_rng(9), k, horizon=10.0)
    rng = np.random.default_rng(9)
    levels = rng.uniform(-1.5, 1.5, size=(k, cols))
    sine = rng.random(size=(k, cols)) < 0.5
    amps = np.where(sine, rng.uniform(0.0, 0.75, size=(k, cols)), 0.0)
    omegas = rng.uniform(0.2, 2.0, size=(k, cols))
    lengths = rng.uniform(2.0, 5.0, size=(k, cols))
    assert np.array_equal(mix[:, 1], levels) and np.array_equal(mix[:, 2], amps) and np.array_equal(mix[:, 3], omegas)
    assert np.array_equal(mix[:, 0, 1:], np.cumsum(lengths[:, :-1], axis=1))
    assert counts.tolist() == np.count_nonzero(mix[:, 0] < 10.0, axis=1).tolist()


def test_plain_episode_starts_draw_what_the_separate_calls_draw() -> None:
    """draw_starts of 50 plain rows (one Generator call) == uniform states, uniform masses, sample_mixtures, in order."""
    from segway_env.config import EnvConfig
    from segway_env.episode import draw_starts
    from segway_env.mixture_batches import sample_mixtures

    config = EnvConfig()
    rng = np.random.default_rng(12)
    start = draw_starts(config, rng, [{}] * 50)
    again = np.random.default_rng(12)
    states = again.uniform(-0.05, 0.05, size=(50, 4))
    masses = again.uniform(60.0, 140.0, size=50)
    mix, counts = sample_mixtures(again, 50, horizon=config.horizon)
    assert np.array_equal(start.states, states) and np.array_equal(start.masses, masses)
    assert np.array_equal(start.mixtures, mix) and np.array_equal(start.counts, counts)
    assert rng.random() == again.random()  # the generator is left where the separate calls leave it
