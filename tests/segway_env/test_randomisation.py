"""Domain randomisation over the board's families: every family is drawn, seeded, and its settings act."""

from __future__ import annotations

from collections import Counter

import gymnasium as gym
import numpy as np
import pytest

from segway_env.randomisation import CHILD_SEED_OFFSET, FAMILY_NAMES, FamilyEnv, board_families


def test_every_family_is_drawn_and_the_draws_repeat_with_the_seed() -> None:
    env = gym.make("Segway-v1", randomise=True)
    families = [env.reset(seed=s)[1]["family"] for s in range(60)]
    assert set(families) == set(FAMILY_NAMES)
    assert [env.reset(seed=s)[1]["family"] for s in range(60)] == families
    masses = [env.reset(seed=s)[1]["rider_mass"] for s in range(60)]
    assert min(masses) >= 40.0 and max(masses) <= 160.0 and max(masses) - min(masses) > 60.0


def test_children_are_seeded_above_every_scenario_and_validation_seed() -> None:
    fam = FamilyEnv(board_families("state"))
    for s in range(5):
        fam.reset(seed=s)
        seed = fam.active.np_random_seed
        assert seed >= CHILD_SEED_OFFSET
    # An unseeded reset after a seeded one continues from seeded generators.
    fam.reset(seed=0)
    a = [fam.reset()[0].tolist() for _ in range(4)]
    fam.reset(seed=0)
    assert [fam.reset()[0].tolist() for _ in range(4)] == a


@pytest.mark.parametrize("family", ["delay", "saturation", "push", "mass-step", "noise"])
def test_family_option_fixes_the_family_and_its_setting_acts(family: str) -> None:
    fam = FamilyEnv(board_families("state"))
    _, info = fam.reset(seed=1, options={"family": family})
    assert info["family"] == family
    env = fam.active
    checks = {
        "delay": env.actuation_delay > 0,
        "saturation": env.force_limit is not None,
        "push": env.pushes is not None,
        "mass-step": env.mass_step is not None,
        "noise": bool(np.any(env.sensor_noise_std)),
    }
    assert checks[family]


def test_unknown_family_is_named() -> None:
    fam = FamilyEnv(board_families("measured"))
    with pytest.raises(ValueError, match="family"):
        fam.reset(seed=0, options={"family": "wind"})


def test_family_weights_are_roughly_uniform_over_variants() -> None:
    fam = FamilyEnv(board_families("state"))
    counts = Counter(fam.reset(seed=s)[1]["family"] for s in range(400))
    assert counts["nominal"] > 40 and counts["push"] > 15
