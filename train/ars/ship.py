"""Shipping an ARS recipe: the median seed by validation objective into the zoo (:mod:`train.export`)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from agents.linear_policy import POLICY_FILE, LinearPolicyAgent
from eval.leaderboard import run_leaderboard
from eval.scenarios import SCENARIO_NAMES
from train.export import copy_files, median_seed, plot_seed_curves, seed_folders, write_seeds

__all__ = ["ship_ars"]

#: What every seed's folder in the zoo holds (a linear policy needs no model file or statistics).
_FILES = ("run.json", POLICY_FILE, "curve.json")


def ship_ars(
    name: str,
    runs: list[Path],
    zoo_dir: Path,
    board_episodes: int | None = None,
    scenarios: tuple[str, ...] | None = None,
) -> dict[str, Any]:
    """Ship the median seed by validation objective to ``zoo_dir/name``; the other seeds go to ``seeds/seed<k>/``.

    ``seeds.json`` keeps every seed's run and board row at shipping time; the leaderboard scores
    the other seeds again beside the shipped one (:mod:`eval.seeds`).
    """
    loaded = {f"seed {json.loads((r / 'run.json').read_text())['seed']}": r for r in runs}
    runs_json = {k: json.loads((r / "run.json").read_text()) for k, r in loaded.items()}
    shipped = median_seed({k: -float(v["validation_objective"]) for k, v in runs_json.items()})
    agents = [LinearPolicyAgent.load(r, name=f"{name} ({k})") for k, r in loaded.items()]
    board = run_leaderboard(
        agents, scenarios or SCENARIO_NAMES, episodes=board_episodes, frequency=False, progress=False
    )
    rows = {row["agent"]: row for row in board.document["rows"]}
    target = zoo_dir / name
    folders = seed_folders(target, {k: int(v["seed"]) for k, v in runs_json.items()}, shipped)
    for k, r in loaded.items():
        copy_files(r, folders[k], _FILES)
    curves = {}
    for k, r in loaded.items():
        pts = [p for p in json.loads((r / "curve.json").read_text()) if "validation_objective" in p]
        curves[k] = [
            {"timesteps": p["env_steps"], "mean_return": -p["validation_objective"], "wall_minutes": p["cpu_minutes"]}
            for p in pts
        ]
    plot_seed_curves(
        curves,
        target / "training_curve.png",
        f"{name}: ARS, linear policy on {runs_json[shipped]['env_id']}",
        ylabel=(
            f"−({runs_json[shipped]['objective']}) on the validation set "
            f"({runs_json[shipped]['config']['validation_episodes']} episodes)"
        ),
        time_label="CPU minutes of the training process",
    )
    seeds = {k: {"run": runs_json[k], "board": rows[f"{name} ({k})"]} for k in loaded}
    return write_seeds(target, name, shipped, seeds, board, int(runs_json[shipped]["timesteps"]))
