"""Fixtures of the evaluator's tests: known-answer agents (``eval_test_agents``) and small scenarios."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from eval.scenarios import EpisodeSpec, Scenario
from segway_env import StepReference


@pytest.fixture
def rest_scenario() -> Scenario:
    """A 1 m step from the exact upright at rest: with zero force nothing moves (known answer)."""
    ep = EpisodeSpec(
        seed=0, rider_mass=100.0, reference=StepReference(1.0), condition="rest", initial_state=(0.0, 0.0, 0.0, 0.0)
    )
    return Scenario("rest", 1, "known answer", (ep,), duration=10.0)


@pytest.fixture
def fall_scenario() -> Scenario:
    """Hold r = 0 from rest; a constant full forward force tips the rider back until it falls."""
    ep = EpisodeSpec(
        seed=0,
        rider_mass=100.0,
        reference=StepReference(0.0),
        condition="push over",
        initial_state=(0.0, 0.0, 0.0, 0.0),
    )
    return Scenario("fall", 1, "known answer with a fall", (ep,), duration=10.0)
