"""``segway-train``: train a PPO / SAC / TD3 / RecurrentPPO agent on a Segway env with SB3.

Example::

    segway-train --algo ppo --env Segway-v0 --timesteps 1000000 --seed 0 --n-envs 8 --out runs/ppo

The run directory receives ``model.zip`` (+ ``vecnormalize.pkl``), ``run.json`` (algo, env id,
seed, steps, wall time, commit, command line, package versions), ``config.yaml`` (the effective
configuration), ``env_spec.json``, ``checkpoints/``, ``monitor/`` (episode returns), ``tb/``
(TensorBoard) and ``training_curve.png``. Ctrl-C or SIGTERM saves a checkpoint before exiting
(exit code 130); ``--resume`` continues from the newest checkpoint with its step count.
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import yaml

from agents.sb3_agent import ALGORITHMS, algorithm_class
from eval.cli_checks import SEED_MAX, int_option, prepare_output_dir
from train.artefacts import git_commit, package_versions, write_json_atomic, write_text_atomic
from train.config import TrainConfig, load_config, parse_overrides, resolve_hyperparams

__all__ = ["latest_checkpoint", "main", "train"]

_CKPT = re.compile(r"model_(\d+)_steps\.zip$")


def _activation(name: str) -> Any:
    import torch.nn as nn

    return {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU}[name]


def _policy_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    kwargs = dict(cfg.policy_kwargs)
    if "activation_fn" in kwargs:
        kwargs["activation_fn"] = _activation(kwargs["activation_fn"])
    return kwargs


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def latest_checkpoint(directory: Path) -> tuple[Path, int] | None:
    """The newest ``checkpoints/model_<steps>_steps.zip`` of a run and its step count, if any."""
    found = [
        (int(m.group(1)), p)
        for p in (directory / "checkpoints").glob("model_*_steps.zip")
        if (m := _CKPT.search(p.name))
    ]
    if not found:
        return None
    steps, path = max(found)
    return path, steps


def _make_venv(cfg: TrainConfig, seed: int, out: Path, vecnormalize: Path | None, start_step: int = 0) -> Any:
    """The training envs; each (re)start logs its episodes to ``monitor/<start_step>/`` (Monitor overwrites)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    import segway_env  # noqa: F401 - registers the ids
    from segway_env.history import HistoryObservation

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


def _save(model: Any, venv: Any, model_path: Path, vn_path: Path) -> None:
    """Model and normalisation statistics, each written atomically."""
    from stable_baselines3.common.vec_env import VecNormalize

    from eval.atomic import atomic_path

    with atomic_path(model_path) as tmp, tmp.open("wb") as fh:
        model.save(fh)
    if isinstance(venv, VecNormalize):
        with atomic_path(vn_path) as tmp:
            venv.save(str(tmp))


class _Checkpoints:
    """SB3 callback factory: a checkpoint every ``freq`` env steps, written atomically."""

    @staticmethod
    def make(freq: int, directory: Path) -> Any:
        from stable_baselines3.common.callbacks import BaseCallback

        class CheckpointAtomic(BaseCallback):
            def __init__(self) -> None:
                super().__init__()
                self._next = 0

            def _on_training_start(self) -> None:
                self._next = (self.num_timesteps // freq + 1) * freq if freq else 0

            def _on_step(self) -> bool:
                if freq and self.num_timesteps >= self._next:
                    save_checkpoint(self.model, directory)
                    self._next += freq
                return True

        return CheckpointAtomic()


def save_checkpoint(model: Any, directory: Path) -> Path:
    """Save ``model`` (and its VecNormalize) as ``checkpoints/model_<steps>_steps.zip``."""
    steps = int(model.num_timesteps)
    path = directory / "checkpoints" / f"model_{steps}_steps.zip"
    _save(model, model.get_env(), path, directory / "checkpoints" / f"vecnormalize_{steps}_steps.pkl")
    if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
        from eval.atomic import atomic_path

        with atomic_path(directory / "checkpoints" / "replay_buffer.pkl") as tmp:
            model.save_replay_buffer(tmp)
    return path


def train(
    cfg: TrainConfig,
    out: Path,
    seed: int,
    resume: bool = False,
    progress_bar: bool = True,
    command: str | None = None,
    callbacks: list[Any] | None = None,
) -> Path:
    """Train ``cfg`` into ``out``; returns the path of the final ``model.zip``."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList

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

    write_text_atomic(out / "config.yaml", yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    write_text_atomic(out / "command.txt", (command or "") + "\n")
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

    remaining = cfg.n_timesteps - done_steps
    started, cpu_started = time.perf_counter(), time.process_time()
    interrupted = False
    if remaining > 0:
        cb = CallbackList([_Checkpoints.make(cfg.checkpoint_freq, out), *(callbacks or [])])
        # SIGTERM (what schedulers and `kill` send) is handled like Ctrl-C: checkpoint, then exit.
        # Signal handlers can only be set in the main thread (Ray Tune runs trainables in threads).
        main_thread = threading.current_thread() is threading.main_thread()
        previous_handler = signal.signal(signal.SIGTERM, _raise_interrupt) if main_thread else None
        try:
            model.learn(
                remaining,
                callback=cb,
                progress_bar=progress_bar,
                reset_num_timesteps=checkpoint is None,
                tb_log_name="run",
            )
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if main_thread:
                signal.signal(signal.SIGTERM, previous_handler)
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu_started
    if interrupted:
        path = save_checkpoint(model, out)
        print(f"\ninterrupted at {model.num_timesteps} steps; saved {path}; continue with --resume", file=sys.stderr)
        raise KeyboardInterrupt
    save_checkpoint(model, out)
    _save(model, venv, out / "model.zip", out / "vecnormalize.pkl")
    previous = json.loads((out / "run.json").read_text()) if (out / "run.json").exists() else {}
    run = {
        "algo": cfg.algo,
        "env_id": cfg.env_id,
        "normalize": cfg.normalize,
        "history": cfg.history,
        "seed": seed,
        "timesteps": int(model.num_timesteps),
        "wall_seconds": round(previous.get("wall_seconds", 0.0) + wall, 2),
        "steps_per_second": round(remaining / wall, 1) if remaining > 0 and wall > 0 else None,
        # CPU time of this process (one torch thread), summed over resumed segments: the training budget.
        "cpu_seconds": round(previous.get("cpu_seconds", 0.0) + cpu, 2),
        "commit": git_commit(),
        "command": command,
        "packages": package_versions(),
        "torch_threads": 1,
    }
    write_json_atomic(out / "run.json", run)
    venv.close()
    from train.curve import plot_training_curve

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
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        cfg = load_config(args.algo, args.env, args.config)
        overrides = parse_overrides(args.hyperparams)
        if args.timesteps is not None:
            overrides["n_timesteps"] = args.timesteps
        if args.n_envs is not None:
            overrides["n_envs"] = args.n_envs
        if args.eval_freq is not None:
            overrides["eval_freq"] = args.eval_freq
        cfg = cfg.with_overrides(**overrides)
        prepare_output_dir(args.out)  # before training, not after it
    except (ValueError, TypeError, FileNotFoundError) as exc:
        print(f"segway-train: error: {exc}", file=sys.stderr)
        return 2
    command = shlex.join(["segway-train", *(argv if argv is not None else sys.argv[1:])])
    from train.callbacks import evaluator_callbacks

    try:
        path = train(
            cfg,
            args.out,
            args.seed,
            resume=args.resume,
            progress_bar=not args.no_progress,
            command=command,
            callbacks=evaluator_callbacks(cfg, args.out),
        )
    except KeyboardInterrupt:
        return 130
    except (FileExistsError, FileNotFoundError) as exc:
        print(f"segway-train: error: {exc}", file=sys.stderr)
        return 2
    print(f"saved {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
