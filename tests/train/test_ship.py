"""-v1 runs: the agent maps -v0 observations as the env does, validation-suite selection, median seed, zoo export."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from agents import SB3Agent
from eval.leaderboard import run_leaderboard
from segway_env import StepReference
from segway_env.formulation import v1_features
from train.cli import train
from train.config import load_config
from train.export import median_seed
from train.ship import ship
from train.validation import validation_suite


def _tiny_run(tmp: Path, env_id: str, seed: int) -> Path:
    cfg = load_config("sac", env_id).with_overrides(
        n_timesteps=200, checkpoint_freq=100, learning_starts=50, batch_size=32, buffer_size=1000
    )
    out = tmp / f"{env_id}-seed{seed}"
    train(cfg, out, seed=seed, progress_bar=False, command="test")
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    tmp = tmp_path_factory.mktemp("v1runs")
    return [_tiny_run(tmp, "Segway-v1", s) for s in (0, 1, 2)]


def test_v1_agent_runs_on_v0_and_sees_what_the_v1_env_shows(runs: list[Path]) -> None:
    agent = SB3Agent.load(runs[0])
    assert agent.env_id == "Segway-v0" and agent.formulation == "Segway-v1"
    e0 = gym.make("Segway-v0")
    e1 = gym.make("Segway-v1")
    opts = {"reference": StepReference(1.0), "rider_mass": 100.0}
    o0, _ = e0.reset(seed=5, options=opts)
    o1, _ = e1.reset(seed=5, options=opts)
    a_v0, _ = agent.predict(o0[None])
    assert agent.obs_normalizer is not None
    normalised = agent.obs_normalizer.normalize_obs(o1[None]).astype(np.float32)
    a_v1, _ = agent.model.predict(normalised, deterministic=True)
    assert np.array_equal(a_v0, np.clip(a_v1, -1, 1))
    assert np.array_equal(v1_features(o0, "state"), o1)


def test_bad_formulation_pairing_is_named(runs: list[Path]) -> None:
    agent = SB3Agent.load(runs[0])
    with pytest.raises(ValueError, match="formulation"):
        SB3Agent(agent.model, "SegwayMeasured-v0", formulation="Segway-v1")


def test_validation_suite_is_deterministic_and_covers_families(runs: list[Path]) -> None:
    from train.validation import checkpoint_agent

    ckpt = sorted((runs[0] / "checkpoints").glob("model_*_steps.zip"))[-1]
    agent = checkpoint_agent(ckpt, "sac", "Segway-v1", 0)
    first = validation_suite(agent, "Segway-v1", episodes=6)
    assert validation_suite(agent, "Segway-v1", episodes=6) == first
    assert first["episodes"] == 6 and len(first["per_family"]) >= 2
    assert first["mean_return"] < 0.0
    with pytest.raises(ValueError, match="episodes"):
        validation_suite(agent, "Segway-v1", episodes=0)


def test_median_seed() -> None:
    assert median_seed({"a": -3.0, "b": -1.0, "c": -2.0}) == "c"
    assert median_seed({"a": -3.0, "b": -1.0}) == "a"
    with pytest.raises(ValueError, match="at least one"):
        median_seed({})


def test_ship_exports_the_median_seed_with_its_spread(runs: list[Path], tmp_path: Path) -> None:
    doc = ship("tiny-v1", runs, tmp_path, episodes=3, board_episodes=1, scenarios=("step",))
    entry = tmp_path / "tiny-v1"
    for name in ("model.zip", "vecnormalize.pkl", "run.json", "selection.json", "seeds.json", "evaluation.json"):
        assert (entry / name).is_file(), name
    assert (entry / "training_curve.png").stat().st_size > 1000
    assert set(doc["seeds"]) == {"seed 0", "seed 1", "seed 2"}
    scores = {k: v["validation"]["mean_return"] for k, v in doc["seeds"].items()}
    assert doc["shipped"] == median_seed(scores)
    selection = json.loads((entry / "selection.json").read_text())
    assert selection["selected_timesteps"] == doc["seeds"][doc["shipped"]]["selected_timesteps"]
    shipped = SB3Agent.load(entry, name="tiny-v1")
    assert shipped.env_id == "Segway-v0"
    evaluation = json.loads((entry / "evaluation.json").read_text())
    assert evaluation["agent"]["agent"] == "tiny-v1"
    # the other seeds ride along as the entry's seed variants, each its own chosen checkpoint
    assert shipped.seed_label == doc["shipped"]
    others = {k for k in doc["seeds"] if k != doc["shipped"]}
    assert set(shipped.seed_variants) == others
    assert sorted(p.name for p in (entry / "seeds").iterdir()) == sorted(k.replace(" ", "") for k in others)
    for label, variant in shipped.seed_variants.items():
        assert variant.name == f"tiny-v1 ({label.replace(' ', '')})" and variant.seed_variants == {}
        steps = json.loads((entry / "seeds.json").read_text())["seeds"][label]["selected_timesteps"]
        source = Path(doc["seeds"][label]["run_dir"]) / "checkpoints" / f"model_{steps}_steps.zip"
        assert (entry / "seeds" / label.replace(" ", "") / "model.zip").read_bytes() == source.read_bytes()
    board = run_leaderboard([shipped], ("step",), episodes=1, frequency=False, progress=False)
    (row,) = (r for r in board.document["rows"] if r["agent"] == "tiny-v1")
    assert row["seeds"]["n_seeds"] == 3


def test_selection_scores_only_checkpoints_from_first(runs: list[Path]) -> None:
    from train.validation import select_v1_checkpoint

    best, table = select_v1_checkpoint(runs[0], "sac", "Segway-v1", 0, episodes=2, first=150)
    assert [r["timesteps"] for r in table] == [200] and best.name == "model_200_steps.zip"
    _, table = select_v1_checkpoint(runs[0], "sac", "Segway-v1", 0, episodes=2, first=10**9)
    assert [r["timesteps"] for r in table] == [200]  # the last one is always a candidate


def test_ship_reuses_a_seed_scored_before(runs: list[Path], tmp_path: Path) -> None:
    ship("tiny-v1", runs[:1], tmp_path, episodes=2, board_episodes=1, scenarios=("step",))
    cache = runs[0] / "v1_selection.json"
    stamp = cache.stat().st_mtime_ns
    ship("tiny-v1", runs[:1], tmp_path, episodes=2, board_episodes=1, scenarios=("step",))
    assert cache.stat().st_mtime_ns == stamp


def test_ship_scores_seeds_on_the_boards_default_scenarios(
    runs: list[Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the seeds' overall scores in seeds.json are the board's only if they are taken on its scenarios
    import train.ship as ship_module
    from eval.scenarios import DEFAULT_SCENARIOS

    asked: list[tuple[str, ...]] = []

    def recording(agents: list[SB3Agent], scenarios: tuple[str, ...], **kwargs: object) -> object:
        asked.append(tuple(scenarios))
        return run_leaderboard(agents, ("step",), **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(ship_module, "run_leaderboard", recording)
    ship("tiny-v1", runs[:1], tmp_path, episodes=2, board_episodes=1)
    assert asked == [tuple(DEFAULT_SCENARIOS)]
