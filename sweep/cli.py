"""``segway-sweep``: train a grid of (algorithm × seed × hyperparameters), score every run against MRAC
with the shared evaluator, and aggregate per family (IQM over seeds, stratified bootstrap interval).

Examples::

    segway-sweep --algos ppo --seeds 0 1 --timesteps 20000 --episodes 1 --scenarios step push --out out/sweep
    segway-sweep --algos ppo --seeds 0 1 2 --grid learning_rate=1e-3,3e-4 --out out/lr   # 2 families x 3 seeds
    segway-sweep --zoo --seeds 0 1 2 3 4 --out out/zoo-seeds     # the zoo's recipes, multi-seed leaderboard rows
    segway-sweep --algos ppo sac --seeds 0 1 --backend ray --address auto --out /mnt/nfs/sweep

Writes ``OUT/trials/<algo>-<hash>-seed<k>/`` (a ``segway-train`` run directory plus ``trial.json``),
``OUT/sweep.md``, ``OUT/sweep.json`` and ``OUT/sweep.png``; prints the aggregate table. Run the same
command again to resume: finished trials are skipped, interrupted ones (Ctrl-C: exit code 130)
continue from their checkpoints. Exit code 1 if a trial failed twice.
"""

from __future__ import annotations

import argparse
import itertools
import shlex
import sys
from pathlib import Path
from typing import Any

from sweep.trials import Family

__all__ = ["build_parser", "families_from_args", "main"]


def build_parser() -> argparse.ArgumentParser:
    from agents.algorithms import ALGORITHMS
    from eval.cli_checks import SEED_MAX, int_option
    from eval.leaderboard import DEFAULT_AGENTS

    p = argparse.ArgumentParser(
        prog="segway-sweep", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--algos", nargs="+", choices=ALGORITHMS, default=[], help="algorithms to train")
    p.add_argument("--zoo", action="store_true", help="add the zoo's recipes (train.zoo.ZOO) as families")
    p.add_argument("--env", default="Segway-v0", help="env id for --algos (default Segway-v0)")
    p.add_argument(
        "--seeds",
        nargs="+",
        type=int_option("--seeds", 0, SEED_MAX),
        required=True,
        help="training seeds, e.g. 0 1 2 3 4",
    )
    p.add_argument(
        "--timesteps",
        type=int_option("--timesteps", 1),
        help="env steps per trial (default: each config's n_timesteps)",
    )
    p.add_argument("--n-envs", type=int_option("--n-envs", 1), help="parallel envs per trial (default: the config's)")
    p.add_argument("--hyperparams", nargs="*", default=[], metavar="KEY=VALUE", help="overrides for every family")
    p.add_argument(
        "--grid",
        nargs="*",
        default=[],
        metavar="KEY=V1,V2",
        help="hyperparameter grid: one family per combination, e.g. learning_rate=1e-3,3e-4",
    )
    p.add_argument("--scenarios", nargs="+", help="evaluator scenarios (default: every scenario)")
    p.add_argument(
        "--episodes",
        type=int_option("--episodes", 1),
        help="seeds per condition in every scenario (default: the scenario's)",
    )
    p.add_argument(
        "--baselines",
        nargs="*",
        default=list(DEFAULT_AGENTS),
        help=f"classical agents scored beside the families (default {' '.join(DEFAULT_AGENTS)})",
    )
    p.add_argument("--backend", choices=("local", "ray", "inline"), default="local", help="where trials run")
    p.add_argument("--address", help="Ray cluster address for --backend ray (e.g. auto, ray://head:10001)")
    p.add_argument(
        "--workers",
        type=int_option("--workers", 1),
        help="local pool size / CPUs of a local Ray instance (default: all cores)",
    )
    p.add_argument(
        "--retries", type=int_option("--retries", 0), default=1, help="retry rounds for failed trials (default 1)"
    )
    p.add_argument("--out", type=Path, required=True, help="sweep folder")
    p.add_argument("--no-plot", action="store_true", help="skip sweep.png")
    return p


def _grid(items: list[str]) -> list[dict[str, Any]]:
    from train.config import parse_overrides

    axes: list[list[dict[str, Any]]] = []
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key or not raw:
            raise ValueError(f"--grid takes key=value1,value2,... items, got {item!r}")
        axes.append([parse_overrides([f"{key}={v}"]) for v in raw.split(",")])
    return [dict(kv for d in combo for kv in d.items()) for combo in itertools.product(*axes)] if axes else [{}]


def families_from_args(args: argparse.Namespace) -> list[Family]:
    """The families the command line asks for (``--algos`` × ``--grid``, plus ``--zoo``)."""
    from train.config import parse_overrides

    common = parse_overrides(args.hyperparams)
    if args.timesteps is not None:
        common["n_timesteps"] = args.timesteps
    if args.n_envs is not None:
        common["n_envs"] = args.n_envs
    common.setdefault("eval_freq", 0)  # the sweep scores every run afterwards; no training-time evaluation
    families = [Family(algo, args.env, {**common, **point}) for algo in args.algos for point in _grid(args.grid)]
    if args.zoo:
        from train.zoo import ZOO

        for entry in (e for e in ZOO if e.trainer != "train.ars"):  # train.ars entries are not SB3 runs
            families.append(Family(entry.algo, entry.env_id, {**entry.overrides, **common}, label=entry.name))
    if not families:
        raise ValueError("no families: give --algos (e.g. --algos ppo) or --zoo")
    return families


def main(argv: list[str] | None = None) -> int:
    from sweep.report import markdown_table, write_report
    from sweep.runner import SweepSpec, run_sweep

    args = build_parser().parse_args(argv)
    from eval.scenarios import SCENARIO_NAMES

    def log(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    try:
        from eval.cli_checks import prepare_output_dir

        prepare_output_dir(args.out)  # before any trial runs, not after
        spec = SweepSpec(
            families=tuple(families_from_args(args)),
            seeds=tuple(args.seeds),
            scenarios=tuple(args.scenarios or SCENARIO_NAMES),
            episodes=args.episodes,
            baselines=tuple(args.baselines),
        )
        result = run_sweep(
            spec,
            args.out,
            backend=args.backend,
            workers=args.workers,
            address=args.address,
            retries=args.retries,
            log=log,
        )
    except (ValueError, ImportError, FileNotFoundError) as exc:
        print(f"segway-sweep: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "segway-sweep: interrupted; the trials' checkpoints are kept: run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    document = write_report(result, args.out, plot=not args.no_plot)
    document["manifest"]["command"] = shlex.join(["segway-sweep", *(argv if argv is not None else sys.argv[1:])])
    from eval.atomic import write_json

    write_json(args.out / "sweep.json", document)
    print(markdown_table(document), end="")
    print(
        f"wrote {args.out / 'sweep.md'}, {args.out / 'sweep.json'}"
        + ("" if args.no_plot else f", {args.out / 'sweep.png'}")
    )
    if result.failed:
        print(f"segway-sweep: {len(result.failed)} trial(s) failed: {', '.join(result.failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
