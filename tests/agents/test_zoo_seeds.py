"""The multi-seed zoo recipe: the shipped seed is the median by validation, and it tracks the 1 m step."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.linear_policy import position_entries
from agents.sb3_agent import SB3Agent
from agents.zoo import ZOO_DIR, load_zoo_agent
from baselines.residual import ResidualLaw
from eval.registry import agent_kind
from train.step_check import step_table


def test_ars_linear_ships_its_median_seed_by_validation_and_carries_the_others() -> None:
    agent = load_zoo_agent("ars-linear")
    runs = {agent.seed_label: json.loads((ZOO_DIR / "ars-linear" / "run.json").read_text())}
    runs |= {label: json.loads((ZOO_DIR / "ars-linear" / "seeds" / label.replace(" ", "") / "run.json").read_text())
             for label in agent.seed_variants}  # fmt: skip
    assert len(runs) >= 3 and len({r["seed"] for r in runs.values()}) == len(runs)
    ranked = sorted(runs, key=lambda k: runs[k]["validation_objective"])
    assert agent.seed_label == ranked[(len(ranked) - 1) // 2]
    assert all(r["objective"] == "log-J" and r["config"]["position_feedback"] is False for r in runs.values())


def test_ars_linear_has_no_position_feedback_so_a_held_step_has_no_steady_state_error() -> None:
    agent = load_zoo_agent("ars-linear")
    for policy in [agent, *agent.seed_variants.values()]:
        assert np.all(policy.weights[position_entries("state")] == 0.0)


@pytest.mark.parametrize("name", ["ars-linear"])
def test_the_pure_learned_agent_tracks_the_1m_step_within_1_1_lqr(name: str) -> None:
    # The zoo's bar for a tracking agent: J <= 1.1 x LQR's at 60, 100 and 140 kg, no fall (4 seeds per mass here).
    rows = step_table(["lqr", name], [60.0, 100.0, 140.0], episodes=4)
    learned = [r for r in rows if r["agent"] == name]
    assert len(learned) == 3
    for r in learned:
        assert r["falls"] == 0, r
        assert r["ratio_to_first"] <= 1.1, r


@pytest.mark.parametrize("name", ["ppo", "sac"])
def test_the_sb3_entries_ship_their_median_seed_on_the_training_task_with_their_budget(name: str) -> None:
    agent = load_zoo_agent(name)
    seeds = json.loads((ZOO_DIR / name / "seeds.json").read_text())
    assert len(seeds["seeds"]) == 3 and len(agent.seed_variants) == 2  # type: ignore[union-attr]
    ranked = sorted(seeds["seeds"], key=lambda k: (seeds["seeds"][k]["validation"]["mean_return"], k))
    assert seeds["shipped"] == agent.seed_label == ranked[1]
    for label in seeds["seeds"]:
        entry = ZOO_DIR / name if label == agent.seed_label else ZOO_DIR / name / "seeds" / label.replace(" ", "")
        run = json.loads((entry / "run.json").read_text())
        assert run["env_id"] == "SegwayTrain-v0" and run["algo"] == name
        assert run["cpu_seconds"] > 0 and run["timesteps"] > 0
    assert agent.training_budget is not None and agent.training_budget["env_steps"] > 0


def test_the_residual_entry_is_a_hybrid_on_lqr_ff_in_every_seed() -> None:
    agent = load_zoo_agent("ppo-residual")
    assert isinstance(agent, SB3Agent)
    assert agent_kind("ppo-residual", agent) == "hybrid"
    assert len(agent.seed_variants) == 2
    for one in (agent, *agent.seed_variants.values()):
        assert one.kind == "hybrid" and one.residual == ResidualLaw("lqr-ff", 0.5)
    seeds = json.loads((ZOO_DIR / "ppo-residual" / "seeds.json").read_text())
    ranked = sorted(seeds["seeds"], key=lambda k: (seeds["seeds"][k]["validation"]["mean_return"], k))
    assert seeds["shipped"] == agent.seed_label == ranked[1]
