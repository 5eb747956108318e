"""tilt-edge and heavy-step: the plant's limit, and every condition where the scenarios' rule puts it."""

from __future__ import annotations

import numpy as np
import pytest

from eval.plant_limits import DEFAULT_MAX_FORCE, lqr_saturating_step, tilt_limit
from eval.registry import make_agent
from eval.runner import ScenarioRun, run_batch
from eval.scenarios import HEAVY_STEPS, TILT_EDGE_FRACTIONS, EpisodeSpec, Scenario, get_scenario
from segway_env import SegwayParams, StepReference
from segway_env.dynamics import segway_rhs

#: The grids the rule scans: 0.01 θ_lim in tilt, 5 cm in step length.
TILT_GRID, STEP_GRID = 0.01, 0.05


@pytest.mark.parametrize("mass", [60.0, 100.0, 140.0, 160.0])
def test_full_force_stops_a_tilt_from_rest_only_below_the_limit(mass: float) -> None:
    limit, params = tilt_limit(mass), SegwayParams(m=mass)
    for factor, sign in ((0.999, -1.0), (1.001, 1.0)):
        theta_ddot = segway_rhs(0.0, [0.0, 0.0, factor * limit, 0.0], DEFAULT_MAX_FORCE, params)[3]
        assert np.sign(theta_ddot) == sign, (mass, factor, theta_ddot)


def test_tilt_limit_refuses_nonsense() -> None:
    with pytest.raises(ValueError, match="rider_mass"):
        tilt_limit(-1.0)
    with pytest.raises(ValueError, match="max_force"):
        tilt_limit(100.0, max_force=0.0)


def _hold(mass: float, theta0: float) -> EpisodeSpec:
    return EpisodeSpec(0, mass, StepReference(0.0), f"{mass} {theta0}", (0.0, 0.0, theta0, 0.0))


def _step(mass: float, length: float) -> EpisodeSpec:
    return EpisodeSpec(0, mass, StepReference(length), f"{mass} {length}", (0.0, 0.0, 0.0, 0.0))


def _falls(agent: str, episodes: list[EpisodeSpec]) -> list[bool]:
    scenario = Scenario("probe", 1, "the rule's grid points", tuple(episodes))
    (runs,) = run_batch([make_agent(agent)], [scenario])
    run = runs["probe"]
    assert isinstance(run, ScenarioRun)
    return [bool(e.metrics["fell"]) for e in run.episodes]


def test_each_condition_is_the_first_grid_point_the_lqr_cannot_recover_from_and_mrac_can() -> None:
    at = [_hold(m, s * f * tilt_limit(m)) for m, f in TILT_EDGE_FRACTIONS.items() for s in (-1.0, 1.0)]
    at += [_step(m, a) for m, a in HEAVY_STEPS.items()]
    before = [_hold(m, s * (f - TILT_GRID) * tilt_limit(m)) for m, f in TILT_EDGE_FRACTIONS.items() for s in (-1, 1)]
    before += [_step(m, a - STEP_GRID) for m, a in HEAVY_STEPS.items()]
    assert all(_falls("lqr", at)), "the LQR recovers from a condition of tilt-edge or heavy-step"
    assert not any(_falls("lqr", before)), "a condition is not the first grid point the LQR fails at"
    assert not any(_falls("mrac", at)), "the normaliser falls at a condition: the scenario would not be scorable"
    assert all(f < 1.0 for f in TILT_EDGE_FRACTIONS.values())
    assert all(a >= 0.9 * lqr_saturating_step() for a in HEAVY_STEPS.values())  # near or past saturation


def test_the_registered_scenarios_hold_those_conditions_from_a_fixed_state() -> None:
    edge, heavy = get_scenario("tilt-edge"), get_scenario("heavy-step")
    assert not edge.moving_reference and heavy.moving_reference
    tilts = sorted({(e.rider_mass, e.initial_state) for e in edge.episodes})
    expected = sorted(
        {(m, (0.0, 0.0, s * f * tilt_limit(m), 0.0)) for m, f in TILT_EDGE_FRACTIONS.items() for s in (-1.0, 1.0)}
    )
    assert tilts == expected
    steps = {(e.rider_mass, e.reference) for e in heavy.episodes}
    assert steps == {(m, StepReference(a)) for m, a in HEAVY_STEPS.items()}
    assert {e.initial_state for e in heavy.episodes} == {(0.0, 0.0, 0.0, 0.0)}
