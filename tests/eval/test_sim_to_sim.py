"""The evaluator's pymunk scenarios ``rigid-body``, ``rough-terrain`` and the sim-to-sim section."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from eval.leaderboard import board_markdown, run_leaderboard
from eval.runner import make_env, run_scenario
from eval.scenarios import SCENARIO_NAMES, Scenario, get_scenario
from segway_env.rigid import SegwayRigidEnv
from segway_env.wheeled import SegwayWheeledEnv

pytest.importorskip("pymunk")


def test_rigid_body_runs_the_episodes_of_step_on_the_other_physics() -> None:
    step, rigid = get_scenario("step"), get_scenario("rigid-body")
    assert [(e.seed, e.rider_mass, e.reference, e.condition) for e in rigid.episodes] == [
        (e.seed, e.rider_mass, e.reference, e.condition) for e in step.episodes
    ]
    assert (step.backend, rigid.backend) == ("lagrangian", "rigid")
    assert rigid.env_id_for("Segway-v0") == "SegwayRigid-v0"
    assert rigid.env_id_for("SegwayMeasured-v0") == "SegwayRigidMeasured-v0"
    assert step.env_id_for("Segway-v0") == "Segway-v0"
    assert {"rigid-body", "rough-terrain"} <= set(SCENARIO_NAMES)
    assert rigid.manifest()["backend"] == "rigid"


def test_make_env_builds_the_backend_of_the_scenario() -> None:
    rigid, rough = get_scenario("rigid-body"), get_scenario("rough-terrain")
    env = make_env("SegwayMeasured-v0", rigid, rigid.episodes[0])
    assert isinstance(env.unwrapped, SegwayRigidEnv) and env.unwrapped.observe == "measured"
    wheeled = make_env("Segway-v0", rough, rough.episodes[0]).unwrapped
    assert isinstance(wheeled, SegwayWheeledEnv) and wheeled.terrain.roughness > 0


def test_lqr_costs_the_same_on_rigid_body_physics_and_more_on_rough_ground() -> None:
    from baselines import LQRAgent

    costs = {}
    for name in ("step", "rigid-body", "rough-terrain"):
        scenario = get_scenario(name)
        run = run_scenario(LQRAgent(), scenario, episodes=scenario.episodes[:2])
        costs[name] = float(np.mean(run.costs))
    assert costs["rigid-body"] == pytest.approx(costs["step"], rel=0.01)  # solver error only
    assert costs["rough-terrain"] > 1.5 * costs["step"]


def test_bad_backend_is_an_error() -> None:
    with pytest.raises(ValueError, match=r"Scenario.backend must be one of \['lagrangian', 'rigid', 'wheeled'\]"):
        replace(get_scenario("step"), backend="mujoco")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="env_id must be one of"):
        get_scenario("rigid-body").env_id_for("CartPole-v1")
    assert isinstance(get_scenario("rough-terrain"), Scenario)


def test_leaderboard_has_the_sim_to_sim_section_for_every_agent() -> None:
    board = run_leaderboard(
        ["lqr", "pid"], ["step", "rigid-body", "rough-terrain"], episodes=1, frequency=False, progress=False
    )
    text = board_markdown(board, plots=[])
    section = text.split("## Sim-to-sim", 1)[1].split("\n## ", 1)[0]
    for agent in ("lqr", "pid", "mrac"):
        assert f"| {agent} | " in section
    assert "J rigid-body | J ratio | Δ score | falls" in section and "J rough-terrain" in section
    assert "SegwayRigid-v0" in board.document["manifest"]["envs"]
