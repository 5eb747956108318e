"""train.ars: the batched search improves J on its own episodes, validates on its own seeds, ships the median seed."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents.linear_policy import LinearPolicyAgent
from eval.scenarios import SEED_BASE
from segway_env.randomisation import CHILD_SEED_OFFSET, VALIDATION_SEED
from train.ars import ARSConfig, draw_scenario, ship_ars, train_ars

TINY = ARSConfig(iterations=2, n_delta=2, n_top=1, episodes=2, validation_episodes=3, validate_every=1)


def test_training_and_validation_episodes_use_no_scenario_seed() -> None:
    train = draw_scenario(np.random.default_rng(0), 5, 2, "t")
    assert len(train.episodes) == 10
    assert all(e.seed >= CHILD_SEED_OFFSET for e in train.episodes)
    assert [e.seed for e in train.episodes[:5]] == [e.seed for e in train.episodes[5:]]  # common episodes per copy
    val = draw_scenario(np.random.default_rng(VALIDATION_SEED), 4, 1, "v", seed=VALIDATION_SEED)
    top = max(SEED_BASE.values()) + 1000
    assert all(e.seed >= VALIDATION_SEED > top for e in val.episodes)


@pytest.mark.parametrize(
    ("kwargs", "match"), [({"n_top": 9}, "n_top"), ({"iterations": 0}, "iterations"), ({"delta_std": 0.0}, "delta_std")]
)
def test_bad_config_is_named(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ARSConfig(**kwargs)  # type: ignore[arg-type]


def test_tiny_runs_ship_the_median_seed(tmp_path: Path) -> None:
    runs = []
    for seed in (0, 1, 2):
        run = train_ars(TINY, seed, tmp_path / f"seed{seed}", log=lambda _line: None)
        assert run["timesteps"] > 0 and run["selected_iteration"] in (1, 2)
        curve = json.loads((tmp_path / f"seed{seed}" / "curve.json").read_text())
        assert [c["iteration"] for c in curve] == [1, 2] and all("validation_J" in c for c in curve)
        runs.append(tmp_path / f"seed{seed}")
    doc = ship_ars("tiny-ars", runs, tmp_path / "zoo", board_episodes=1, scenarios=("step",))
    ranked = sorted(doc["seeds"], key=lambda k: -doc["seeds"][k]["run"]["validation_J"])
    assert doc["shipped"] == ranked[1]
    entry = tmp_path / "zoo" / "tiny-ars"
    agent = LinearPolicyAgent.load(entry)
    assert agent.env_id == "Segway-v0"
    assert (entry / "training_curve.png").stat().st_size > 1000
    assert json.loads((entry / "evaluation.json").read_text())["agent"]["agent"] == "tiny-ars"


def test_a_history_policy_on_the_measured_formulation_trains(tmp_path: Path) -> None:
    cfg = ARSConfig(iterations=1, n_delta=1, n_top=1, episodes=1, validation_episodes=2, observe="measured", history=2)
    run = train_ars(cfg, 0, tmp_path, log=lambda _line: None)
    agent = LinearPolicyAgent.load(tmp_path)
    assert run["env_id"] == "SegwayMeasured-v1"
    assert agent.env_id == "SegwayMeasured-v0" and agent.history == 2 and agent.weights.shape == (10,)
