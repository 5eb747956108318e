"""``python -m train.zoo``: the recipe that (re)trains every zoo entry and exports it to ``agents/zoo/``.

Each entry is a ``segway-train`` run (config from ``train/hyperparams/<algo>.yml`` plus the
overrides listed here) into ``runs/zoo/<name>/``, then an export: the model, its
``VecNormalize`` statistics, ``run.json``, ``config.yaml``, ``training_curve.png`` and
``evaluation.json`` (the entry's leaderboard row from the shared evaluator, every scenario,
without the frequency analysis) are copied to ``agents/zoo/<name>/`` (:mod:`train.export`).
``make zoo`` runs it all; ``--export-only`` re-exports finished runs. Wall times are in
``agents/zoo/RECIPE.md``.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from agents.zoo import ZOO_DIR
from train.ars.config import ARSConfig
from train.ars.search import train_seeds
from train.ars.ship import ship_ars
from train.callbacks import evaluator_callbacks
from train.cli import train
from train.config import load_config
from train.interrupt import EXIT_INTERRUPTED
from train.ship import export_run, ship

__all__ = ["ZOO", "ZooEntry", "main"]


@dataclass(frozen=True)
class ZooEntry:
    """One shipped agent: its name, algorithm, env, seed and config overrides."""

    name: str
    algo: str
    env_id: str
    seed: int = 0
    overrides: dict[str, Any] = field(default_factory=dict)
    #: ``segway-train`` (one seed, then :func:`train.ship.export_run`), ``train.ship`` (a ``segway-train``
    #: run per seed of ``seeds``, then :func:`train.ship.ship`: chosen on validation, median seed shipped)
    #: or ``train.ars`` (a run per seed of ``seeds`` with :func:`train.ars.search.train_seeds`, then
    #: :func:`train.ars.ship.ship_ars`).
    trainer: str = "segway-train"
    #: The search settings of a ``train.ars`` entry (agents/zoo/RECIPE.md).
    ars: ARSConfig | None = None
    #: Training seeds of a ``train.ship`` or ``train.ars`` entry; a ``train.ship`` entry's validation-suite
    #: episodes per checkpoint and the first checkpoint it scores (env steps): the last five or six
    #: checkpoints of each seed.
    seeds: tuple[int, ...] = ()
    validation_episodes: int = 20
    first: int = 0


#: ``python -m train.ars --iterations 80 --episodes 32 --directions 16 --top 8 --anneal 0.2
#: --validation-episodes 96 --no-position-feedback`` (agents/zoo/RECIPE.md).
_ARS_RECIPE = ARSConfig(
    iterations=80, episodes=32, n_delta=16, n_top=8, anneal=0.2, validation_episodes=96, position_feedback=False
)
_ARS_SEEDS = (0, 1, 2)  # the median by validation is shipped

#: The ``ppo-residual`` recipe over the ``SegwayTrain-v0`` PPO entry: a residual on ``lqr-ff``
#: (``clip(a_lqr-ff + 0.5 a, −1, 1)``, :mod:`baselines.residual`) exploring gently (σ = e⁻³ ≈ 0.05)
#: around a law that already balances, every start kept, training steps up to 2.5 m (the default
#: draws stop at 1.5 m, short of the long steps where the linear law saturates; agents/zoo/RECIPE.md).
_RESIDUAL_RECIPE: dict[str, Any] = {
    "n_timesteps": 600_000,
    "checkpoint_freq": 50_000,
    "env_kwargs": {
        "residual": "lqr-ff",
        "residual_scale": 0.5,
        "training_references": {"step_amplitude": [0.2, 2.5]},
    },
    "policy_kwargs": {"net_arch": [64, 64], "activation_fn": "tanh", "log_std_init": -3.0},
    "gamma": 0.995,
    "gae_lambda": 0.98,
}

ZOO = (
    ZooEntry("ppo", "ppo", "SegwayTrain-v0", trainer="train.ship", seeds=(300, 301, 302), first=1_600_000),
    ZooEntry(
        "ppo-residual",
        "ppo",
        "SegwayTrain-v0",
        overrides=_RESIDUAL_RECIPE,
        trainer="train.ship",
        seeds=(200, 201, 202),
        validation_episodes=40,
        first=400_000,
    ),
    ZooEntry("sac", "sac", "SegwayTrain-v0", trainer="train.ship", seeds=(0, 1, 2), first=120_000),
    ZooEntry("ars-linear", "ars-linear", "Segway-v1", trainer="train.ars", ars=_ARS_RECIPE, seeds=_ARS_SEEDS),
    ZooEntry(
        "ars-filter",
        "ars-linear",
        "SegwayMeasured-v1",
        trainer="train.ars",
        ars=replace(_ARS_RECIPE, observe="measured", filters=(0.02, 0.05)),
        seeds=_ARS_SEEDS,
    ),
)


def _train_and_ship(entry: ZooEntry, run_dir: Path, train_first: bool) -> None:
    """Train (or resume) every seed of a ``train.ship`` entry into ``run_dir/seed<k>/``, then ship the median seed."""
    runs = [run_dir / f"seed{seed}" for seed in entry.seeds]
    if train_first:
        cfg = load_config(entry.algo, entry.env_id).with_overrides(**entry.overrides)
        for seed, out in zip(entry.seeds, runs, strict=True):
            if (out / "run.json").exists():
                continue
            resume = (out / "checkpoints").is_dir()
            print(f"training {entry.name} seed {seed}: {entry.algo} on {entry.env_id}, {cfg.n_timesteps} steps")
            train(cfg, out, seed, resume=resume, progress_bar=False, command=f"python -m train.zoo --only {entry.name}")
    document = ship(
        entry.name, runs, ZOO_DIR, episodes=entry.validation_episodes, board_episodes=None, first=entry.first
    )
    print(f"exported {ZOO_DIR / entry.name}: shipped {document['shipped']}")


def _train_and_ship_ars(entry: ZooEntry, run_dir: Path, train_first: bool) -> None:
    """Train (or resume) every seed of a ``train.ars`` entry into ``run_dir/seed<k>/``, then ship the median seed."""
    if entry.ars is None:
        raise ValueError(f"zoo entry {entry.name!r}: a train.ars entry needs its ARSConfig (ars=...)")
    runs = [run_dir / f"seed{seed}" for seed in entry.seeds]
    if train_first:
        train_seeds(entry.ars, list(entry.seeds), run_dir, resume=True)
    document = ship_ars(entry.name, runs, ZOO_DIR)
    print(f"exported {ZOO_DIR / entry.name}: shipped {document['shipped']}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m train.zoo", description=__doc__)
    parser.add_argument("--only", nargs="+", choices=[e.name for e in ZOO], help="entries to build (default all)")
    parser.add_argument("--runs", type=Path, default=Path("runs/zoo"), help="where the training runs go")
    parser.add_argument("--export-only", action="store_true", help="export finished runs without training")
    args = parser.parse_args(argv)
    for entry in ZOO:
        if args.only and entry.name not in args.only:
            continue
        run_dir = args.runs / entry.name
        try:
            if entry.trainer == "train.ars":
                _train_and_ship_ars(entry, run_dir, train_first=not args.export_only)
                continue
            if entry.trainer == "train.ship":
                _train_and_ship(entry, run_dir, train_first=not args.export_only)
                continue
        except KeyboardInterrupt:
            return EXIT_INTERRUPTED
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
        print(f"exported {export_run(run_dir, entry.name)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
