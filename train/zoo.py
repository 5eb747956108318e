"""``python -m train.zoo``: the recipe that (re)trains every zoo entry and exports it to ``agents/zoo/``.

Each entry is a ``segway-train`` run (config from ``train/hyperparams/<algo>.yml`` plus the
overrides listed here) into ``runs/zoo/<name>/``, then an export: the model, its
``VecNormalize`` statistics, ``run.json``, ``config.yaml``, ``training_curve.png`` and
``evaluation.json`` (the entry's leaderboard row from the shared evaluator, every scenario,
without the frequency analysis) are copied to ``agents/zoo/<name>/``. ``make zoo`` runs it all;
``--export-only`` re-exports finished runs. Wall times on this project's 2-core machine are in
``agents/zoo/RECIPE.md``.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.sb3_agent import SB3Agent
from agents.zoo import ZOO_DIR
from train.artefacts import write_json_atomic

__all__ = ["ZOO", "ZooEntry", "copy_checkpoint", "export", "main", "write_evaluation"]


@dataclass(frozen=True)
class ZooEntry:
    """One shipped agent: its name, algorithm, env, seed and config overrides."""

    name: str
    algo: str
    env_id: str
    seed: int = 0
    overrides: dict[str, Any] = field(default_factory=dict)
    #: ``segway-train`` (one seed, then :func:`export`), ``train.ship`` (a ``segway-train`` run per seed of
    #: ``seeds``, then :func:`train.ship.ship`: chosen on validation, median seed shipped) or ``train.ars``.
    trainer: str = "segway-train"
    #: ``python -m train.ars`` options of a ``train.ars`` entry (agents/zoo/RECIPE.md).
    ars_args: tuple[str, ...] = ()
    #: Training seeds of a ``train.ship`` entry, its validation-suite episodes per checkpoint and the
    #: first checkpoint it scores (env steps): the last five or six checkpoints of each seed.
    seeds: tuple[int, ...] = ()
    validation_episodes: int = 20
    first: int = 0


_ARS_RECIPE = (
    "--iterations", "80", "--episodes", "32", "--directions", "16", "--top", "8", "--anneal", "0.2",
    "--validation-episodes", "96", "--no-position-feedback",
)  # fmt: skip

ZOO = (
    ZooEntry("ppo", "ppo", "SegwayTrain-v0", trainer="train.ship", seeds=(100, 101, 102), first=400_000),
    ZooEntry("sac", "sac", "SegwayTrain-v0", trainer="train.ship", seeds=(0, 1, 2), first=80_000),
    ZooEntry("ars-linear", "ars-linear", "Segway-v1", trainer="train.ars", ars_args=_ARS_RECIPE),
    ZooEntry(
        "ars-filter",
        "ars-linear",
        "SegwayMeasured-v1",
        trainer="train.ars",
        ars_args=("--measured", "--filters", "0.02", "0.05", *_ARS_RECIPE),
    ),
)
_FILES = ("run.json", "config.yaml", "training_curve.png", "evaluations.json")


def export(
    run_dir: Path, name: str, zoo_dir: Path = ZOO_DIR, episodes: int | None = None, validation_episodes: int = 10
) -> Path:
    """Copy a finished run into ``zoo_dir/name`` and write its ``evaluation.json``.

    The shipped model is the checkpoint with the best return on validation episodes of the
    training distribution (:mod:`train.select`; ``selection.json`` lists every checkpoint's
    return). ``episodes`` overrides the scenarios' seeds per condition (tests use 1; the zoo uses
    the defaults).
    """
    import json

    from eval.leaderboard import run_leaderboard
    from train.select import select_checkpoint

    if not (run_dir / "run.json").is_file():
        raise FileNotFoundError(f"{run_dir} holds no finished run (no run.json); train it first")
    run = json.loads((run_dir / "run.json").read_text())
    target = zoo_dir / name
    target.mkdir(parents=True, exist_ok=True)
    for file in _FILES:
        if (run_dir / file).is_file():
            shutil.copy2(run_dir / file, target / file)
    best, table = select_checkpoint(
        run_dir, run["algo"], run["env_id"], int(run.get("history", 0)), validation_episodes
    )
    steps = copy_checkpoint(best, target)
    write_json_atomic(
        target / "selection.json",
        {"selected_timesteps": steps, "trained_timesteps": run["timesteps"], "rule": "best validation return "
         "(training distribution, seeds from train.select.VALIDATION_SEED)", "checkpoints": table},
    )  # fmt: skip
    board = run_leaderboard([SB3Agent.load(target, name=name)], episodes=episodes, frequency=False, progress=False)
    rows = {row["agent"]: row for row in board.document["rows"]}
    write_evaluation(target, rows[name], steps, board)
    return target


def copy_checkpoint(checkpoint: Path, target: Path) -> int:
    """Copy ``model_<steps>_steps.zip`` (and its statistics) to ``target`` as the entry's model; returns ``steps``."""
    steps = int(checkpoint.name.split("_")[1])
    shutil.copy2(checkpoint, target / "model.zip")
    vn = checkpoint.with_name(f"vecnormalize_{steps}_steps.pkl")
    if vn.is_file():
        shutil.copy2(vn, target / "vecnormalize.pkl")
    return steps


def write_evaluation(target: Path, row: dict[str, Any], steps: int, board: Any) -> None:
    """``target/evaluation.json``: the entry's leaderboard row, MRAC's row and the board's manifest."""
    rows = {r["agent"]: r for r in board.document["rows"]}
    write_json_atomic(
        target / "evaluation.json",
        {
            "agent": row,
            "selected_timesteps": steps,
            "mrac": rows.get("mrac"),
            "manifest": board.document["manifest"],
            "wall_seconds": board.wall_time,
        },
    )


def _train_and_ship(entry: ZooEntry, run_dir: Path, train: bool) -> None:
    """Train (or resume) every seed of a ``train.ship`` entry into ``run_dir/seed<k>/``, then ship the median seed."""
    from train.cli import train as train_run
    from train.config import load_config
    from train.ship import ship

    runs = [run_dir / f"seed{seed}" for seed in entry.seeds]
    if train:
        cfg = load_config(entry.algo, entry.env_id).with_overrides(**entry.overrides)
        for seed, out in zip(entry.seeds, runs, strict=True):
            if (out / "run.json").exists():
                continue
            resume = (out / "checkpoints").is_dir()
            print(f"training {entry.name} seed {seed}: {entry.algo} on {entry.env_id}, {cfg.n_timesteps} steps")
            train_run(
                cfg, out, seed, resume=resume, progress_bar=False, command=f"python -m train.zoo --only {entry.name}"
            )
    document = ship(
        entry.name, runs, ZOO_DIR, episodes=entry.validation_episodes, board_episodes=None, first=entry.first
    )
    print(f"exported {ZOO_DIR / entry.name}: shipped {document['shipped']}")


def main(argv: list[str] | None = None) -> int:
    from train.callbacks import evaluator_callbacks
    from train.cli import train
    from train.config import load_config

    parser = argparse.ArgumentParser(prog="python -m train.zoo", description=__doc__)
    parser.add_argument("--only", nargs="+", choices=[e.name for e in ZOO], help="entries to build (default all)")
    parser.add_argument("--runs", type=Path, default=Path("runs/zoo"), help="where the training runs go")
    parser.add_argument("--export-only", action="store_true", help="export finished runs without training")
    args = parser.parse_args(argv)
    for entry in ZOO:
        if args.only and entry.name not in args.only:
            continue
        run_dir = args.runs / entry.name
        if entry.trainer == "train.ars":  # seeds 0-2, median by validation shipped (agents/zoo/RECIPE.md)
            from train.ars import main as ars_main

            ship = ["--ship-only"] if args.export_only else []
            ars_main(["--seeds", "0", "1", "2", *entry.ars_args, "--out", str(run_dir), "--name", entry.name, *ship])
            continue
        if entry.trainer == "train.ship":
            _train_and_ship(entry, run_dir, train=not args.export_only)
            continue
        if not args.export_only:
            cfg = load_config(entry.algo, entry.env_id).with_overrides(**entry.overrides)
            resume = (run_dir / "checkpoints").is_dir() and not (run_dir / "run.json").exists()
            print(f"training {entry.name}: {entry.algo} on {entry.env_id}, {cfg.n_timesteps} steps", file=sys.stderr)
            train(
                cfg,
                run_dir,
                entry.seed,
                resume=resume,
                command=f"python -m train.zoo --only {entry.name}",
                callbacks=evaluator_callbacks(cfg, run_dir),
            )
        print(f"exported {export(run_dir, entry.name)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
