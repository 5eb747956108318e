"""``segway-train``: train a PPO / SAC / TD3 / RecurrentPPO agent on a Segway env with SB3.

Example::

    segway-train --algo ppo --env Segway-v0 --timesteps 1000000 --seed 0 --n-envs 8 --out runs/ppo

The run directory receives ``model.zip`` (+ ``vecnormalize.pkl``), ``run.json`` (algo, env id,
seed, steps, wall time, commit, command line, package versions), ``config.yaml`` (the effective
configuration), ``env_spec.json``, ``checkpoints/``, ``monitor/`` (episode returns), ``tb/``
(TensorBoard) and ``training_curve.png``. Ctrl-C or SIGTERM, at any moment, stops at the next safe
point (:mod:`train.interrupt`), saves a checkpoint and exits with code 130; ``--resume`` continues
from the newest checkpoint with its step count.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import torch
import torch.nn as nn
import yaml
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

import segway_env  # noqa: F401 - registers the ids
from agents.algorithms import ALGORITHMS, algorithm_class
from baselines.residual import ResidualLaw
from eval.cli_checks import SEED_MAX, int_option, prepare_output_dir
from segway_env.history import HistoryObservation
from train.artefacts import git_commit, package_versions, write_json_atomic, write_text_atomic
from train.callbacks import evaluator_callbacks
from train.checkpoints import latest_checkpoint, prune_checkpoints, save_checkpoint, save_model
from train.config import ACTIVATIONS, TrainConfig, load_config, parse_overrides, resolve_hyperparams
from train.curve import plot_training_curve
from train.interrupt import EXIT_INTERRUPTED, deferred_interrupts, stop_callback
from train.segments import SEGMENTS_FILE, add_segment, totals

__all__ = ["ResumeMismatch", "build_parser", "main", "train"]


def _policy_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    kwargs = dict(cfg.policy_kwargs)
    if "activation_fn" in kwargs:
        kwargs["activation_fn"] = getattr(nn, ACTIVATIONS[kwargs["activation_fn"]])
    return kwargs


def _make_venv(cfg: TrainConfig, seed: int, out: Path, vecnormalize: Path | None, start_step: int = 0) -> Any:
    """The training envs; each (re)start logs its episodes to ``monitor/<start_step>/`` (Monitor overwrites)."""
    venv = make_vec_env(
        cfg.env_id,
        n_envs=cfg.n_envs,
        seed=seed,
        env_kwargs=cfg.env_kwargs,
        monitor_dir=str(out / "monitor" / f"{start_step:010d}"),
        wrapper_class=HistoryObservation if cfg.history else None,  # type: ignore[arg-type]
        wrapper_kwargs={"k": cfg.history} if cfg.history else None,
    )
    if vecnormalize is not None:
        return VecNormalize.load(str(vecnormalize), venv)
    if cfg.normalize:
        return VecNormalize(venv, **cfg.normalize_kwargs)
    return venv


def _residual(cfg: TrainConfig) -> dict[str, Any]:
    """``{"residual": {"law", "scale"}, "kind": "hybrid"}`` of a residual run (``env_kwargs`` ``residual``), else ``{}``."""
    law = cfg.env_kwargs.get("residual")
    if law is None:
        return {}
    return {"residual": ResidualLaw(law, cfg.env_kwargs.get("residual_scale", 1.0)).to_dict(), "kind": "hybrid"}


def _record(cfg: TrainConfig, seed: int) -> dict[str, Any]:
    """What a model file must carry to be scored alone (:mod:`agents.bundle`): a residual's base law too."""
    return {
        "algo": cfg.algo,
        "env_id": cfg.env_id,
        "history": cfg.history,
        "normalize": cfg.normalize,
        "seed": seed,
        **_residual(cfg),
    }


class _Checkpoints(BaseCallback):  # type: ignore[misc]
    """A checkpoint every ``freq`` env steps (0: none), written atomically; only the ``keep`` newest kept (0: all)."""

    def __init__(self, freq: int, directory: Path, record: dict[str, Any], keep: int = 0) -> None:
        super().__init__()
        self._freq, self._directory, self._record, self._keep = freq, directory, record, keep
        self._next = 0

    def _on_training_start(self) -> None:
        self._next = (self.num_timesteps // self._freq + 1) * self._freq if self._freq else 0

    def _on_step(self) -> bool:
        if self._freq and self.num_timesteps >= self._next:
            save_checkpoint(self.model, self._directory, self._record)
            prune_checkpoints(self._directory, self._keep)
            self._next += self._freq
        return True


def train(
    cfg: TrainConfig,
    out: Path,
    seed: int,
    resume: bool = False,
    progress_bar: bool = True,
    command: str | None = None,
    callbacks: list[Any] | None = None,
    resume_hint: str = "continue with --resume",
    keep_checkpoints: int = 0,
) -> Path:
    """Train ``cfg`` into ``out``; returns the path of the final ``model.zip``.

    Raises ``KeyboardInterrupt`` after saving a checkpoint when SIGINT or SIGTERM arrived (at any
    moment; see :mod:`train.interrupt`), and prints where it is and ``resume_hint``.
    ``keep_checkpoints`` > 0 keeps only that many newest periodic checkpoints (0: all).
    """
    with deferred_interrupts() as stop:
        stop.hint = resume_hint
        path = _train(cfg, out, seed, resume, progress_bar, command, callbacks, stop, keep_checkpoints)
        if stop.requested:
            raise KeyboardInterrupt
        return path


def _end_segment(out: Path, model: Any, segment: tuple[int, float, float]) -> None:
    """Record the segment that started at ``segment = (steps, wall clock, process CPU clock)``."""
    add_segment(
        out, segment[0], model.num_timesteps, time.perf_counter() - segment[1], time.process_time() - segment[2]
    )


def _interrupted(model: Any, out: Path, stop: Any, record: dict[str, Any], segment: tuple[int, float, float]) -> None:
    path = save_checkpoint(model, out, record)
    _end_segment(out, model, segment)
    cause = stop.name if stop.requested else "KeyboardInterrupt"
    print(f"\n{cause}: stopped at {model.num_timesteps} steps; saved {path}; {stop.hint}", file=sys.stderr)
    raise KeyboardInterrupt


#: Settings a resumed run may change: how long it runs and how often it saves or scores. Every other
#: setting is the run's own: the model's shapes, what it sees, and the hyperparameters and
#: ``VecNormalize`` settings that the loaded model and statistics keep whatever the config says.
_FREE_ON_RESUME = ("n_timesteps", "checkpoint_freq", "eval_freq")


class ResumeMismatch(ValueError):
    """``--resume`` of a run with settings that cannot continue it."""


def _check_resumable(cfg: TrainConfig, out: Path) -> None:
    """``--resume`` with settings other than the run's (beyond :data:`_FREE_ON_RESUME`) is a named error, not a traceback."""
    path = out / "config.yaml"
    if not path.is_file():
        return
    saved = yaml.safe_load(path.read_text()) or {}
    now = yaml.safe_load(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    keys = [k for k in dict.fromkeys([*saved, *now]) if k not in _FREE_ON_RESUME]
    changed = [f"{k} {saved.get(k)!r} -> {now.get(k)!r}" for k in keys if saved.get(k) != now.get(k)]
    if changed:
        raise ResumeMismatch(
            f"--resume: the run in {out} was started with other settings ({'; '.join(changed)}); resume it with "
            f"its own (--algo {saved.get('algo')} --env {saved.get('env_id')}, see {path}; only "
            f"{', '.join(_FREE_ON_RESUME)} may change) or start a new run in another --out"
        )


def _train(
    cfg: TrainConfig,
    out: Path,
    seed: int,
    resume: bool,
    progress_bar: bool,
    command: str | None,
    callbacks: list[Any] | None,
    stop: Any,
    keep_checkpoints: int,
) -> Path:
    torch.set_num_threads(1)
    prepare_output_dir(out, option="out")  # a named error now, not an OSError at the first save
    algo_cls = algorithm_class(cfg.algo)
    checkpoint = latest_checkpoint(out) if resume else None
    if resume and checkpoint is None:
        raise FileNotFoundError(f"--resume: no checkpoint in {out / 'checkpoints'}; start the run without --resume")
    if not resume and (out / "run.json").exists():
        raise FileExistsError(
            f"{out} already holds a finished run; pass --resume to continue it or choose another --out"
        )
    if checkpoint is not None:
        _check_resumable(cfg, out)

    write_text_atomic(out / "config.yaml", yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    write_text_atomic(out / "command.txt", (command or "") + "\n")
    record = _record(cfg, seed)
    done_steps = 0
    if checkpoint is not None:
        model_path, done_steps = checkpoint
        vn = model_path.with_name(f"vecnormalize_{done_steps}_steps.pkl")
        venv = _make_venv(cfg, seed + done_steps, out, vn if vn.exists() else None, start_step=done_steps)
        model = algo_cls.load(model_path, env=venv, device="cpu", tensorboard_log=str(out / "tb"))
        buffer = out / "checkpoints" / "replay_buffer.pkl"
        if hasattr(model, "load_replay_buffer") and buffer.exists():
            model.load_replay_buffer(buffer)
    else:
        venv = _make_venv(cfg, seed, out, None)
        model = algo_cls(
            cfg.policy,
            venv,
            seed=seed,
            verbose=0,
            device="cpu",
            tensorboard_log=str(out / "tb"),
            policy_kwargs=_policy_kwargs(cfg),
            **resolve_hyperparams(cfg.algo, cfg.hyperparams),
        )
    spec = venv.get_attr("spec", [0])[0]
    write_text_atomic(out / "env_spec.json", spec.to_json() + "\n")
    segment = (done_steps, time.perf_counter(), time.process_time())
    if stop.requested:  # during start-up: the model as built (or as resumed) is the checkpoint
        _interrupted(model, out, stop, record, segment)

    remaining = cfg.n_timesteps - done_steps
    if remaining > 0:
        checkpoints = _Checkpoints(cfg.checkpoint_freq, out, record, keep_checkpoints)
        cb = CallbackList([checkpoints, *(callbacks or []), stop_callback(stop)])
        try:
            model.learn(
                remaining,
                callback=cb,
                progress_bar=progress_bar,
                reset_num_timesteps=checkpoint is None,
                tb_log_name="run",
            )
        except KeyboardInterrupt:
            if stop.requested:  # a second signal: stop at once, as its note said
                raise
            _interrupted(model, out, stop, record, segment)  # raised by other code (a callback, a notebook)
    if stop.requested and model.num_timesteps < cfg.n_timesteps:
        _interrupted(model, out, stop, record, segment)
    save_checkpoint(model, out, record)
    save_model(model, venv, out / "model.zip", out / "vecnormalize.pkl", record)
    _end_segment(out, model, segment)
    wall, cpu, trained = totals(out)  # every segment: the first start and each --resume
    run = {
        "algo": cfg.algo,
        "env_id": cfg.env_id,
        "normalize": cfg.normalize,
        "history": cfg.history,
        **_residual(cfg),
        "seed": seed,
        "timesteps": int(model.num_timesteps),
        "wall_seconds": round(wall, 2),
        "steps_per_second": round(trained / wall, 1) if trained > 0 and wall > 0 else None,
        "segments": len(json.loads((out / SEGMENTS_FILE).read_text())),
        # CPU time of the training process (one torch thread), summed over every segment: the training budget.
        "cpu_seconds": round(cpu, 2),
        "commit": git_commit(),
        "command": command,
        "packages": package_versions(),
        "torch_threads": 1,
    }
    write_json_atomic(out / "run.json", run)
    venv.close()
    plot_training_curve(out)
    return out / "model.zip"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="segway-train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--algo", required=True, choices=ALGORITHMS, help="learning algorithm")
    p.add_argument("--env", default="Segway-v0", help="env id (default Segway-v0)")
    p.add_argument(
        "--timesteps", type=int_option("--timesteps", 1), help="total env steps (default: the config's n_timesteps)"
    )
    p.add_argument(
        "--seed", type=int_option("--seed", 0, SEED_MAX), default=0, help="seed of the envs and the model (default 0)"
    )
    p.add_argument("--n-envs", type=int_option("--n-envs", 1), help="parallel envs (default: the config's n_envs)")
    p.add_argument("--out", type=Path, required=True, help="run directory")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its newest checkpoint")
    p.add_argument("--config", type=Path, help="YAML file keyed by env id (default train/hyperparams/<algo>.yml)")
    p.add_argument(
        "--hyperparams", nargs="*", default=[], metavar="KEY=VALUE", help="overrides, e.g. learning_rate=1e-3"
    )
    p.add_argument(
        "--eval-freq", type=int_option("--eval-freq", 0), help="env steps between evaluator scores (0: none)"
    )
    p.add_argument(
        "--keep-checkpoints",
        type=int_option("--keep-checkpoints", 0),
        default=0,
        metavar="N",
        help="keep only the N newest periodic checkpoints (default 0: all; train.ship chooses among them)",
    )
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    with deferred_interrupts() as stop:  # from the start: a signal at any moment leaves a checkpoint
        code = _main(argv)
        return EXIT_INTERRUPTED if stop.requested else code


def _main(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    try:
        overrides = parse_overrides(args.hyperparams)
        if args.timesteps is not None:
            overrides["n_timesteps"] = args.timesteps
        if args.n_envs is not None:
            overrides["n_envs"] = args.n_envs
        if args.eval_freq is not None:
            overrides["eval_freq"] = args.eval_freq
        cfg = load_config(args.algo, args.env, args.config, overrides)
        prepare_output_dir(args.out)  # before training, not after it
    except (ValueError, TypeError, FileNotFoundError) as exc:
        print(f"segway-train: error: {exc}", file=sys.stderr)
        return 2
    command = shlex.join(["segway-train", *(argv if argv is not None else sys.argv[1:])])
    try:
        path = train(
            cfg,
            args.out,
            args.seed,
            resume=args.resume,
            progress_bar=not args.no_progress,
            command=command,
            callbacks=evaluator_callbacks(cfg, args.out),
            keep_checkpoints=args.keep_checkpoints,
        )
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except (FileExistsError, FileNotFoundError, ResumeMismatch) as exc:
        print(f"segway-train: error: {exc}", file=sys.stderr)
        return 2
    print(f"saved {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
