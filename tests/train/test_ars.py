"""train.ars: the batched search improves J on its own episodes, validates on its own seeds, ships the median seed."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents.linear_policy import LinearPolicyAgent, position_entries
from eval.scenarios import SEED_BASE
from segway_env.randomisation import CHILD_SEED_OFFSET, VALIDATION_SEED
from train.ars.cli import build_parser, config_from_args, main
from train.ars.config import BOARD_FAMILY_SHARES, ARSConfig, episode_objective
from train.ars.episodes import draw_scenario
from train.ars.search import train_ars
from train.ars.ship import ship_ars
from train.ars.state import CHECKPOINT_FILE
from train.zoo import ZOO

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
    ("kwargs", "match"),
    [
        ({"n_top": 9}, "n_top"),
        ({"iterations": 0}, "iterations"),
        ({"delta_std": 0.0}, "delta_std"),
        ({"objective": "J2"}, "objective"),
        ({"anneal": 0.0}, "anneal"),
        ({"anneal": 1.5}, "anneal"),
    ],
)
def test_bad_config_is_named(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ARSConfig(**kwargs)  # type: ignore[arg-type]


def test_log_objective_prefers_the_policy_better_on_most_episodes() -> None:
    # Policy 0 is twice as good on three episodes and loses one expensive episode; the mean J prefers policy 1.
    costs = np.array([[0.5, 0.5, 0.5, 60.0], [1.0, 1.0, 1.0, 50.0]])
    assert np.argmin(episode_objective(costs, "log-J")) == 0
    assert np.argmin(episode_objective(costs, "J")) == 1
    with pytest.raises(ValueError, match="objective"):
        episode_objective(costs, "median")


def test_annealing_shrinks_step_and_noise_to_the_given_fraction() -> None:
    cfg = ARSConfig(iterations=11, anneal=0.2)
    assert cfg.factor(1) == 1.0 and cfg.factor(11) == pytest.approx(0.2)
    assert cfg.factor(6) == pytest.approx(0.2**0.5)
    assert ARSConfig(iterations=5).factor(5) == 1.0


@pytest.mark.slow
def test_tiny_runs_ship_the_median_seed(tmp_path: Path) -> None:
    runs = []
    for seed in (0, 1, 2):
        run = train_ars(TINY, seed, tmp_path / f"seed{seed}", log=lambda _line: None)
        assert run["timesteps"] > 0 and run["selected_iteration"] in (1, 2)
        curve = json.loads((tmp_path / f"seed{seed}" / "curve.json").read_text())
        assert [c["iteration"] for c in curve] == [1, 2] and all("validation_objective" in c for c in curve)
        assert run["objective"] == "log-J" and run["validation_objective"] == min(
            c["validation_objective"] for c in curve
        )
        runs.append(tmp_path / f"seed{seed}")
    doc = ship_ars("tiny-ars", runs, tmp_path / "zoo", board_episodes=1, scenarios=("step",))
    ranked = sorted(doc["seeds"], key=lambda k: doc["seeds"][k]["run"]["validation_objective"])
    assert doc["shipped"] == ranked[1]
    entry = tmp_path / "zoo" / "tiny-ars"
    agent = LinearPolicyAgent.load(entry)
    assert agent.env_id == "Segway-v0"
    assert agent.seed_label == doc["shipped"]
    assert sorted(agent.seed_variants) == sorted(k for k in doc["seeds"] if k != doc["shipped"])
    for label, variant in agent.seed_variants.items():
        trained = LinearPolicyAgent.load(tmp_path / label.replace(" ", ""))
        assert np.array_equal(variant.weights, trained.weights) and variant.seed_label == label
    assert (entry / "training_curve.png").stat().st_size > 1000
    assert json.loads((entry / "evaluation.json").read_text())["agent"]["agent"] == "tiny-ars"


def test_a_history_policy_on_the_measured_formulation_trains(tmp_path: Path) -> None:
    cfg = ARSConfig(iterations=1, n_delta=1, n_top=1, episodes=1, validation_episodes=2, observe="measured", history=2)
    run = train_ars(cfg, 0, tmp_path, log=lambda _line: None)
    agent = LinearPolicyAgent.load(tmp_path)
    assert run["env_id"] == "SegwayMeasured-v1"
    assert agent.env_id == "SegwayMeasured-v0" and agent.history == 2 and agent.weights.shape == (10,)


def test_without_position_feedback_the_position_weights_stay_zero(tmp_path: Path) -> None:
    cfg = ARSConfig(iterations=2, n_delta=2, n_top=1, episodes=2, validation_episodes=2, position_feedback=False)
    train_ars(cfg, 0, tmp_path, log=lambda _line: None)
    agent = LinearPolicyAgent.load(tmp_path)
    assert agent.weights[5] == 0.0 and np.count_nonzero(agent.weights[:5]) == 5
    assert position_entries("measured", 3).tolist() == [False, False, False, True] * 3 + [False] * 3


def test_the_board_mix_draws_nominal_dynamics_as_often_as_the_board_scores_them() -> None:
    families = [
        e.condition.split()[-1] for e in draw_scenario(np.random.default_rng(1), 2000, 1, "t", mix="board").episodes
    ]
    share = families.count("nominal") / len(families)
    assert abs(share - BOARD_FAMILY_SHARES["nominal"] / sum(BOARD_FAMILY_SHARES.values())) < 0.04
    uniform = [e.condition.split()[-1] for e in draw_scenario(np.random.default_rng(1), 2000, 1, "t").episodes]
    assert abs(uniform.count("nominal") / len(uniform) - 0.2) < 0.04  # 2 of the 10 variants
    with pytest.raises(ValueError, match="mix"):
        ARSConfig(mix="scenario")
    with pytest.raises(ValueError, match="sine_omega"):
        ARSConfig(sine_omega=(0.8, 0.2))


class _Stop(Exception):
    pass


def _stop_after(iteration: int) -> object:
    def log(line: str) -> None:
        if f" it {iteration}:" in line:
            raise _Stop

    return log


def _timeless(curve: list[dict[str, float]]) -> list[dict[str, float]]:
    return [{k: v for k, v in row.items() if not k.endswith("_minutes")} for row in curve]


@pytest.mark.slow
def test_an_interrupted_run_keeps_its_checkpoint_and_resumes_to_the_same_numbers(tmp_path: Path) -> None:
    cfg = ARSConfig(iterations=4, n_delta=2, n_top=1, episodes=2, validation_episodes=2, validate_every=2)
    whole = train_ars(cfg, 1, tmp_path / "whole", log=lambda _line: None)
    cut = tmp_path / "cut"
    with pytest.raises(_Stop):
        train_ars(cfg, 1, cut, log=_stop_after(3))
    saved = json.loads((cut / CHECKPOINT_FILE).read_text())
    assert saved["iteration"] == 2 and saved["best"][3] == 2
    assert LinearPolicyAgent.load(cut).weights.tolist() == saved["best"][1]  # the best policy so far is on disk
    with pytest.raises(FileExistsError, match="pass --resume"):
        train_ars(cfg, 1, cut, log=lambda _line: None)
    with pytest.raises(ValueError, match="iterations"):
        train_ars(ARSConfig(**{**cfg.__dict__, "iterations": 5}), 1, cut, log=lambda _line: None, resume=True)
    lines: list[str] = []
    resumed = train_ars(cfg, 1, cut, log=lines.append, resume=True)
    assert lines[0] == "seed 1: resumed after iteration 2 of 4" and " it 3:" in lines[1]
    assert not (cut / CHECKPOINT_FILE).exists()
    for key in ("timesteps", "selected_iteration", "validation_objective", "validation_J"):
        assert resumed[key] == whole[key], key
    assert LinearPolicyAgent.load(cut).weights.tolist() == LinearPolicyAgent.load(tmp_path / "whole").weights.tolist()
    assert _timeless(json.loads((cut / "curve.json").read_text())) == _timeless(
        json.loads((tmp_path / "whole" / "curve.json").read_text())
    )
    with pytest.raises(FileNotFoundError, match=r"no checkpoint\.json"):
        train_ars(cfg, 1, tmp_path / "fresh", log=lambda _line: None, resume=True)


def test_the_cli_refuses_to_overwrite_an_interrupted_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = ARSConfig(iterations=2, n_delta=1, n_top=1, episodes=1, validation_episodes=2)
    with pytest.raises(_Stop):
        train_ars(cfg, 0, tmp_path / "seed0", log=_stop_after(2))
    args = ["--seeds", "0", "--iterations", "2", "--directions", "1", "--top", "1", "--episodes", "1"]
    args += ["--validation-episodes", "2", "--out", str(tmp_path)]
    assert main(args) == 2
    assert "pass --resume" in capsys.readouterr().err
    assert main([*args, "--resume"]) == 0
    assert (tmp_path / "seed0" / "run.json").is_file() and not (tmp_path / "seed0" / CHECKPOINT_FILE).exists()


@pytest.mark.parametrize(
    ("entry", "options"),
    [
        ("ars-linear", []),
        ("ars-filter", ["--measured", "--filters", "0.02", "0.05"]),
    ],
)
def test_the_zoo_recipe_is_the_command_line_recipe_md_gives(entry: str, options: list[str]) -> None:
    """train.zoo calls the search with a config; it is the one ``python -m train.ars`` builds from RECIPE.md's options."""
    recipe = ["--iterations", "80", "--episodes", "32", "--directions", "16", "--top", "8", "--anneal", "0.2"]
    recipe += ["--validation-episodes", "96", "--no-position-feedback", *options, "--out", "unused"]
    zoo = {e.name: e for e in ZOO}[entry]
    assert zoo.ars == config_from_args(build_parser().parse_args(recipe))
    assert zoo.seeds == (0, 1, 2)
