"""``python -m train.ship``: a multi-seed ``-v1`` recipe into the zoo, chosen on validation, never on the benchmark.

For every seed's run directory (``segway-sweep`` trials or ``segway-train`` runs of one recipe):

1. every checkpoint is scored on the ``-v1`` validation suite (:mod:`train.validation`) and the
   best one is that seed's agent (the table is kept in the run's ``v1_selection.json`` and reused
   while the run, the suite size and ``--first`` are unchanged);
2. the seeds are ranked by their agent's validation return and the **median seed** is shipped to
   ``agents/zoo/<name>/`` (model, statistics, ``run.json``, ``config.yaml``), the other seeds' chosen
   checkpoints to ``agents/zoo/<name>/seeds/seed<k>/`` (the board scores them beside it);
3. every seed's agent is scored on the board (:func:`eval.leaderboard.run_leaderboard`, without the
   frequency analysis) for the spread over seeds, written to ``seeds.json`` (with each seed's
   training budget and its training-episode fall rate over the last 10 % of its steps) beside the
   shipped agent's ``evaluation.json`` and ``selection.json``;
4. ``training_curve.png`` plots every seed's validation return against env steps and against
   wall-clock minutes of its (one-thread) training process.

Example::

    python -m train.ship --name sac-v1 --runs out/sweep-sac-v1/trials/sac-*-seed*
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path
from typing import Any

from train.artefacts import write_json_atomic

__all__ = ["main", "median_seed", "plot_seed_curves", "ship"]

_FILES = ("run.json", "config.yaml")


def median_seed(scores: dict[str, float]) -> str:
    """The run whose score is the median (the lower middle for an even count)."""
    if not scores:
        raise ValueError("median_seed needs at least one run")
    ranked = sorted(scores, key=lambda k: (scores[k], k))
    return ranked[(len(ranked) - 1) // 2]


def _wall_minutes(run_dir: Path, checkpoint: Path) -> float:
    """Minutes from the run's first Monitor start to the checkpoint's write."""
    starts = []
    for path in (run_dir / "monitor").glob("*/*.monitor.csv"):
        with path.open() as fh:
            starts.append(float(json.loads(fh.readline().lstrip("#"))["t_start"]))
    if not starts:
        return float("nan")
    return (checkpoint.stat().st_mtime - min(starts)) / 60.0


def plot_seed_curves(
    curves: dict[str, list[dict[str, Any]]],
    target: Path,
    title: str,
    ylabel: str = "validation return (-v1 suite)",
    time_label: str = "wall-clock minutes (1 torch thread, nice 10, shared 2-core machine)",
) -> Path:
    """Validation score (``mean_return``) of every seed against env steps and against time (``wall_minutes``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from eval.atomic import atomic_path

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for label, rows in sorted(curves.items()):
        steps = [r["timesteps"] for r in rows]
        ret = [r["mean_return"] for r in rows]
        axes[0].plot(steps, ret, "o-", ms=3, label=label)
        axes[1].plot([r["wall_minutes"] for r in rows], ret, "o-", ms=3, label=label)
    axes[0].set_xlabel("environment steps")
    axes[1].set_xlabel(time_label)
    for ax in axes:
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)
    return target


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
    from agents.sb3_agent import SB3Agent
    from eval.leaderboard import run_leaderboard
    from segway_env.formulation import BASE_IDS
    from train.curve import training_fall_rate
    from train.select import checkpoint_agent
    from train.validation import select_v1_checkpoint
    from train.zoo import copy_checkpoint, write_evaluation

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
                run_dir, run["algo"], run["env_id"], int(run.get("history", 0)), episodes, first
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
    target.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(target / "seeds", ignore_errors=True)
    copied = {}
    for label, entry in chosen.items():
        dest = target if label == shipped else target / "seeds" / label.replace(" ", "")
        dest.mkdir(parents=True, exist_ok=True)
        for file in _FILES:
            shutil.copy2(Path(entry["run_dir"]) / file, dest / file)
        copied[label] = copy_checkpoint(entry["best"], dest)
    info, steps = chosen[shipped], copied[shipped]
    run = info["run"]
    write_json_atomic(
        target / "selection.json",
        {
            "selected_timesteps": steps,
            "trained_timesteps": run["timesteps"],
            "rule": "best mean return on the -v1 validation suite (train.validation, seeds from "
            "segway_env.randomisation.VALIDATION_SEED); shipped seed = median seed by that return",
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
            )
        )
    from eval.scenarios import SCENARIO_NAMES

    board = run_leaderboard(
        agents, scenarios or SCENARIO_NAMES, episodes=board_episodes, frequency=False, progress=False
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
            "board": rows[f"{name} ({label})"],
        }
        for label, entry in chosen.items()
    }
    document = {"shipped": shipped, "seeds": seeds, "mrac": rows.get("mrac"), "manifest": board.document["manifest"]}
    write_json_atomic(target / "seeds.json", document)
    write_evaluation(target, {**rows[f"{name} ({shipped})"], "agent": name}, steps, board)
    return document


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.ship", description=__doc__)
    p.add_argument("--name", required=True, help="zoo entry name, e.g. sac-v1")
    p.add_argument("--runs", nargs="+", type=Path, required=True, help="one finished run directory per seed")
    p.add_argument("--zoo-dir", type=Path, help="default agents/zoo")
    p.add_argument("--episodes", type=int, default=40, help="validation-suite episodes per checkpoint (default 40)")
    p.add_argument("--first", type=int, default=0, help="score only checkpoints of this many steps or more")
    p.add_argument("--board-episodes", type=int, help="seeds per condition on the board (default: the scenarios')")
    args = p.parse_args(argv)
    from agents.zoo import ZOO_DIR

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
