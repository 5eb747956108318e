"""SegwayParams and MassRange: Table 1 defaults, validation messages, derived quantities."""

from __future__ import annotations

import dataclasses
import math

import pytest

from segway_env import MassRange, SegwayParams


def test_table1_defaults() -> None:
    p = SegwayParams()
    assert (p.M, p.m, p.b, p.l, p.I, p.g) == (10.0, 100.0, 0.25, 1.7, 2.5, 9.8)


def test_derived_quantities() -> None:
    p = SegwayParams()
    assert p.total_mass == pytest.approx(110.0)
    assert p.pivot_inertia == pytest.approx(2.5 + 100 * 1.7**2)
    assert p.denominator == pytest.approx(2.5 * 110 + 10 * 100 * 1.7**2)


def test_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        SegwayParams().m = 50.0  # type: ignore[misc]


@pytest.mark.parametrize("field", ["M", "m", "l", "I", "g"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_rejected_naming_field(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=rf"SegwayParams\.{field} must be > 0, got {value}"):
        SegwayParams(**{field: value})


@pytest.mark.parametrize("field", ["M", "m", "b", "l", "I", "g"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_rejected(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=rf"SegwayParams\.{field} must be finite"):
        SegwayParams(**{field: value})


def test_negative_friction_rejected() -> None:
    with pytest.raises(ValueError, match=r"SegwayParams\.b must be >= 0, got -0.1"):
        SegwayParams(b=-0.1)
    assert SegwayParams(b=0.0).b == 0.0


def test_non_number_rejected() -> None:
    with pytest.raises(TypeError, match=r"SegwayParams\.m must be a real number"):
        SegwayParams(m="100")  # type: ignore[arg-type]


def test_with_rider_mass_validates() -> None:
    assert SegwayParams().with_rider_mass(60).m == 60.0
    with pytest.raises(ValueError, match=r"SegwayParams\.m must be > 0"):
        SegwayParams().with_rider_mass(-5.0)


def test_mass_range() -> None:
    r = MassRange(60.0, 140.0)
    assert r.contains(60.0) and r.contains(140.0) and not r.contains(40.0)
    with pytest.raises(ValueError, match=r"low <= high, got low=140\.0 > high=60\.0; swap"):
        MassRange(140.0, 60.0)
    with pytest.raises(ValueError, match=r"MassRange\.low must be > 0"):
        MassRange(0.0, 10.0)
