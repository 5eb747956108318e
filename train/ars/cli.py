"""The command line of ``python -m train.ars`` (its help is the :mod:`train.ars` package docstring)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import train.ars
from agents.zoo import ZOO_DIR
from train.ars.config import MIXES, OBJECTIVES, ARSConfig
from train.ars.search import train_seeds
from train.ars.ship import ship_ars
from train.interrupt import EXIT_INTERRUPTED

__all__ = ["build_parser", "config_from_args", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The options of ``python -m train.ars``; the search settings default to :class:`ARSConfig`'s."""
    p = argparse.ArgumentParser(
        prog="python -m train.ars", description=train.ars.__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--iterations", type=int, default=ARSConfig.iterations)
    p.add_argument(
        "--episodes", type=int, default=ARSConfig.episodes, help="training episodes per candidate and iteration"
    )
    p.add_argument("--objective", choices=OBJECTIVES, default=ARSConfig.objective, help="what the search minimises")
    p.add_argument(
        "--anneal", type=float, default=ARSConfig.anneal, help="step and noise at the last iteration, relative"
    )
    p.add_argument(
        "--validation-episodes", type=int, default=ARSConfig.validation_episodes, help="episodes of the validation set"
    )
    p.add_argument("--mix", choices=MIXES, default=ARSConfig.mix, help="how episodes draw a disturbance family")
    p.add_argument(
        "--sine-omega", type=float, nargs=2, default=ARSConfig.sine_omega, help="training sine frequencies, rad/s"
    )
    p.add_argument(
        "--no-position-feedback",
        action="store_true",
        help="hold the weights on the absolute position at 0 (no steady-state error on a held reference)",
    )
    p.add_argument("--directions", type=int, default=ARSConfig.n_delta, help="random directions per iteration")
    p.add_argument("--top", type=int, default=ARSConfig.n_top, help="best directions kept per iteration")
    p.add_argument("--measured", action="store_true", help="SegwayMeasured-v1 (noisy x, θ) instead of Segway-v1")
    p.add_argument("--history", type=int, default=0, help="steps of feature and action history (default 0)")
    p.add_argument(
        "--filters", type=float, nargs="+", default=[], help="time constants (s) of filtered-derivative features"
    )
    p.add_argument("--out", type=Path, required=True, help="one sub-folder seed<k> per seed")
    p.add_argument("--name", help="ship the median seed to agents/zoo/<name> (default: do not ship)")
    p.add_argument("--ship-only", action="store_true", help="ship finished runs without training")
    p.add_argument(
        "--resume", action="store_true", help="continue interrupted runs from their checkpoint.json (same options)"
    )
    return p


def config_from_args(args: argparse.Namespace) -> ARSConfig:
    """The :class:`ARSConfig` of parsed options (a ``ValueError`` naming a bad setting)."""
    return ARSConfig(
        iterations=args.iterations,
        episodes=args.episodes,
        n_delta=args.directions,
        n_top=args.top,
        objective=args.objective,
        anneal=args.anneal,
        mix=args.mix,
        position_feedback=not args.no_position_feedback,
        sine_omega=tuple(args.sine_omega),
        validation_episodes=args.validation_episodes,
        observe="measured" if args.measured else "state",
        history=args.history,
        filters=tuple(args.filters),
    )


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        cfg = config_from_args(args)
    except ValueError as exc:
        print(f"train.ars: error: {exc}", file=sys.stderr)
        return 2
    runs = [args.out / f"seed{s}" for s in args.seeds]
    if not args.ship_only:
        try:
            train_seeds(cfg, args.seeds, args.out, resume=args.resume)
        except (FileExistsError, ValueError) as exc:
            print(f"train.ars: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            return EXIT_INTERRUPTED
    if args.name:
        doc = ship_ars(args.name, runs, ZOO_DIR)
        for k, v in doc["seeds"].items():
            run = v["run"]
            print(
                f"{k}: validation {run['objective']} {run['validation_objective']:.3f}, board score {v['board']['score']}"
            )
        print(f"shipped {doc['shipped']} as {args.name}")
    return 0
