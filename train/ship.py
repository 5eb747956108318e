"""``python -m train.ship``: a multi-seed ``-v1`` recipe into the zoo, chosen on validation, never on the benchmark.

For every seed's run directory (``segway-sweep`` trials or ``segway-train`` runs of one recipe):

1. every checkpoint is scored on the ``-v1`` validation suite (:mod:`train.validation`) and the
   best one is that seed's agent (the table is kept in the run's ``v1_selection.json`` and reused
   while the run, the suite size and ``--first`` are unchanged);
2. the seeds are ranked by their agent's validation return and the **median seed** is shipped to
   ``agents/zoo/<name>/`` (model, statistics, ``run.json``, ``config.yaml``), the other seeds' chosen
   checkpoints to ``agents/zoo/<name>/seeds/seed<k>/`` (the board scores them beside it);
3. every seed's agent is scored on the board's default scenarios
   (:data:`eval.scenarios.DEFAULT_SCENARIOS`, :func:`eval.leaderboard.run_leaderboard` without the
   frequency analysis) for the spread over seeds, so the shipped seed's overall score is the
   board's; written to ``seeds.json`` (with each seed's training budget, its training-episode
   fall rate over the last 10 % of its steps and the validation return of every checkpoint it
   scored, which shows a relapse) beside the shipped agent's ``evaluation.json`` and
   ``selection.json``;
4. ``training_curve.png`` plots every seed's validation return against env steps and against
   wall-clock minutes of its (one-thread) training process.

Example::

    python -m train.ship --name sac-v1 --runs out/sweep-sac-v1/trials/sac-*-seed*
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from agents.sb3_agent import SB3Agent
from agents.zoo import ZOO_DIR
from baselines.residual import residual_law
from eval.leaderboard import run_leaderboard
from eval.scenarios import DEFAULT_SCENARIOS
from segway_env.formulation import BASE_IDS
from train.artefacts import write_json_atomic
from train.curve import training_fall_rate
from train.export import (
    copy_checkpoint,
    copy_files,
    median_seed,
    plot_seed_curves,
    seed_folders,
    write_evaluation,
    write_seeds,
)
from train.validation import checkpoint_agent, select_checkpoint, select_v1_checkpoint

__all__ = ["export_run", "main", "ship"]

_FILES = ("run.json", "config.yaml")
#: How ``selection.json`` names the validation seeds (one constant for every trainer).
_SEED_RULE = "seeds from segway_env.randomisation.VALIDATION_SEED"
#: What a single-seed run's export copies beside the model, when the run has it.
_RUN_FILES = ("run.json", "config.yaml", "training_curve.png", "evaluations.json")


def _wall_minutes(run_dir: Path, checkpoint: Path) -> float:
    """Minutes from the run's first Monitor start to the checkpoint's write."""
    starts = []
    for path in (run_dir / "monitor").glob("*/*.monitor.csv"):
        with path.open() as fh:
            starts.append(float(json.loads(fh.readline().lstrip("#"))["t_start"]))
    if not starts:
        return float("nan")
    return (checkpoint.stat().st_mtime - min(starts)) / 60.0


def ship(
    name: str,
    runs: list[Path],
    zoo_dir: Path,
    episodes: int,
    board_episodes: int | None,
    scenarios: tuple[str, ...] | None = None,
    first: int = 0,
) -> dict[str, Any]:
    """Select, rank, export and score (the module docstring); returns what ``seeds.json`` holds."""
    chosen: dict[str, dict[str, Any]] = {}
    curves: dict[str, list[dict[str, Any]]] = {}
    for run_dir in runs:
        run = json.loads((run_dir / "run.json").read_text())
        if run["env_id"] not in BASE_IDS:
            raise ValueError(f"{run_dir} trained on {run['env_id']!r}; train.ship ships -v1 runs ({list(BASE_IDS)})")
        cache = run_dir / "v1_selection.json"
        key = {"episodes": episodes, "first": first, "timesteps": run["timesteps"]}
        cached = json.loads(cache.read_text()) if cache.is_file() else {}
        if cached.get("key") == key:  # the same suite on the same finished run: scored before
            table = cached["table"]
            best = Path(max(table, key=lambda r: float(r["mean_return"]))["path"])
        else:
            best, table = select_v1_checkpoint(
                run_dir,
                run["algo"],
                run["env_id"],
                int(run.get("history", 0)),
                episodes,
                first,
                residual_law(run.get("residual")),
            )
            for row in table:
                row["wall_minutes"] = _wall_minutes(run_dir, Path(row["path"]))
            write_json_atomic(cache, {"key": key, "table": table})
        label = f"seed {run['seed']}"
        curves[label] = table
        top = max(table, key=lambda r: float(r["mean_return"]))
        chosen[label] = {"run_dir": str(run_dir), "run": run, "best": best, "validation": top, "checkpoints": table}
        print(f"{label}: best checkpoint {best.name}, validation return {top['mean_return']:.1f}", file=sys.stderr)
    shipped = median_seed({k: float(v["validation"]["mean_return"]) for k, v in chosen.items()})

    # The shipped seed's chosen checkpoint is the entry; the other seeds' go to seeds/seed<k>/, loaded as the
    # entry's seed_variants and scored by the board beside it.
    target = zoo_dir / name
    folders = seed_folders(target, {label: int(entry["run"]["seed"]) for label, entry in chosen.items()}, shipped)
    copied = {}
    for label, entry in chosen.items():
        copy_files(Path(entry["run_dir"]), folders[label], _FILES)
        copied[label] = copy_checkpoint(entry["best"], folders[label])
    info, steps = chosen[shipped], copied[shipped]
    run = info["run"]
    write_json_atomic(
        target / "selection.json",
        {
            "selected_timesteps": steps,
            "trained_timesteps": run["timesteps"],
            "rule": f"best mean return on the -v1 validation suite (train.validation, {_SEED_RULE}); "
            "shipped seed = median seed by that return",
            "checkpoints": [{k: v for k, v in r.items() if k != "path"} for r in info["checkpoints"]],
        },
    )
    plot_seed_curves(curves, target / "training_curve.png", f"{name}: {run['algo']} on {run['env_id']}")

    agents = []
    for label, entry in chosen.items():
        hist = int(entry["run"].get("history", 0))
        inner = checkpoint_agent(entry["best"], entry["run"]["algo"], entry["run"]["env_id"], hist)
        base = BASE_IDS[entry["run"]["env_id"]]
        agents.append(
            SB3Agent(
                inner.model,
                base,
                inner.obs_normalizer,
                name=f"{name} ({label})",
                history=hist,
                formulation=entry["run"]["env_id"],
                residual=residual_law(entry["run"].get("residual")),
            )
        )
    board = run_leaderboard(
        agents, scenarios or DEFAULT_SCENARIOS, episodes=board_episodes, frequency=False, progress=False
    )
    rows = {row["agent"]: row for row in board.document["rows"]}
    seeds = {
        label: {
            "run_dir": entry["run_dir"],
            "timesteps_trained": entry["run"]["timesteps"],
            "wall_seconds": entry["run"]["wall_seconds"],
            "cpu_seconds": entry["run"].get("cpu_seconds"),
            "training_fall_rate_last_10pct": training_fall_rate(Path(entry["run_dir"])),
            "selected_timesteps": int(entry["validation"]["timesteps"]),
            "validation": {k: v for k, v in entry["validation"].items() if k != "path"},
            "scored_checkpoints": [
                {k: row[k] for k in ("timesteps", "mean_return", "fall_rate")} for row in entry["checkpoints"]
            ],
            "board": rows[f"{name} ({label})"],
        }
        for label, entry in chosen.items()
    }
    return write_seeds(target, name, shipped, seeds, board, steps)


def export_run(
    run_dir: Path, name: str, zoo_dir: Path = ZOO_DIR, episodes: int | None = None, validation_episodes: int = 10
) -> Path:
    """Copy one finished ``segway-train`` run into ``zoo_dir/name`` and write its ``evaluation.json``.

    The shipped model is the checkpoint with the best return on validation episodes of the
    training distribution (:func:`train.validation.select_checkpoint`; ``selection.json`` lists
    every checkpoint's return). ``episodes`` overrides the scenarios' seeds per condition (tests
    use 1; the zoo uses the defaults).
    """
    if not (run_dir / "run.json").is_file():
        raise FileNotFoundError(f"{run_dir} holds no finished run (no run.json); train it first")
    run = json.loads((run_dir / "run.json").read_text())
    target = zoo_dir / name
    target.mkdir(parents=True, exist_ok=True)
    copy_files(run_dir, target, [file for file in _RUN_FILES if (run_dir / file).is_file()])
    best, table = select_checkpoint(
        run_dir, run["algo"], run["env_id"], int(run.get("history", 0)), validation_episodes
    )
    steps = copy_checkpoint(best, target)
    write_json_atomic(
        target / "selection.json",
        {"selected_timesteps": steps, "trained_timesteps": run["timesteps"], "rule": "best validation return "
         f"(training distribution, {_SEED_RULE})", "checkpoints": table},
    )  # fmt: skip
    board = run_leaderboard([SB3Agent.load(target, name=name)], episodes=episodes, frequency=False, progress=False)
    rows = {row["agent"]: row for row in board.document["rows"]}
    write_evaluation(target, rows[name], steps, board)
    return target


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.ship", description=__doc__)
    p.add_argument("--name", required=True, help="zoo entry name, e.g. sac-v1")
    p.add_argument("--runs", nargs="+", type=Path, required=True, help="one finished run directory per seed")
    p.add_argument("--zoo-dir", type=Path, help="default agents/zoo")
    p.add_argument("--episodes", type=int, default=40, help="validation-suite episodes per checkpoint (default 40)")
    p.add_argument("--first", type=int, default=0, help="score only checkpoints of this many steps or more")
    p.add_argument("--board-episodes", type=int, help="seeds per condition on the board (default: the scenarios')")
    args = p.parse_args(argv)
    missing = [str(r) for r in args.runs if not (r / "run.json").is_file()]
    if missing:
        print(f"train.ship: error: no finished run (run.json) in {missing}", file=sys.stderr)
        return 2
    doc = ship(args.name, args.runs, args.zoo_dir or ZOO_DIR, args.episodes, args.board_episodes, first=args.first)
    for label, seed in doc["seeds"].items():
        print(f"{label}: validation {seed['validation']['mean_return']:.1f}, board score {seed['board']['score']}")
    print(f"shipped {doc['shipped']} as {args.name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
