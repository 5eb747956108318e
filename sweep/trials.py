"""Sweep trials: one ``segway-train`` run of an agent family with one seed, scored by the shared evaluator.

A *family* is an algorithm, an env id and a set of config overrides (``n_timesteps``,
``learning_rate``, ...); its id is ``<algo>-<hash>``, the hash being the first 8 hex digits of the
SHA-1 of the canonical JSON of ``(algo, env_id, overrides)``. A *trial* is a family with a seed; it
trains with :func:`train.cli.train` into ``<out>/trials/<algo>-<hash>-seed<k>/`` (the same run
artefacts as ``segway-train``: ``model.zip``, ``vecnormalize.pkl``, ``run.json``, ``config.yaml``,
...), then runs every sweep scenario with :func:`sweep.grid.evaluate_agent`, and writes
``trial.json`` atomically beside ``run.json``: its status (``running``, ``done``, ``failed``), every
attempt with its error and traceback, the per-episode costs ``J`` and the scores against MRAC.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import os
import shutil
import time
import traceback
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "TRIAL_FILE",
    "Family",
    "InjectedFailure",
    "TrialTask",
    "read_trial",
    "run_trial",
    "trial_is_done",
]

TRIAL_FILE = "trial.json"
#: Bumped when the layout of ``trial.json`` changes.
TRIAL_SCHEMA_VERSION = 1


class InjectedFailure(RuntimeError):
    """Raised by a trial whose task asks for a failure (the sweep's crash-retry test hook)."""


def _canonical(data: Any) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)


@dataclass(frozen=True)
class Family:
    """An agent family: algorithm, env id and config overrides (everything but the seed).

    Parameters
    ----------
    algo : str
        ``ppo``, ``sac``, ``td3`` or ``recurrent_ppo``.
    env_id : str
        ``Segway-v0`` or ``SegwayMeasured-v0``.
    overrides : mapping
        :meth:`train.config.TrainConfig.with_overrides` arguments (JSON-ready values).
    label : str, optional
        A display name (the zoo entry's name); the id does not depend on it.
    """

    algo: str
    env_id: str
    overrides: Mapping[str, Any] = field(default_factory=dict)
    label: str | None = None

    @property
    def family_id(self) -> str:
        """``<algo>-<8 hex digits of SHA-1 of (algo, env_id, overrides)>``."""
        digest = hashlib.sha1(_canonical([self.algo, self.env_id, dict(self.overrides)]).encode()).hexdigest()
        return f"{self.algo}-{digest[:8]}"

    @property
    def name(self) -> str:
        """The label if given, else the id."""
        return self.label or self.family_id

    def config(self) -> Any:
        """The validated :class:`train.config.TrainConfig` (raises ``ValueError`` on a bad override)."""
        from train.config import load_config

        return load_config(self.algo, self.env_id).with_overrides(**dict(self.overrides))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "family_id": self.family_id,
            "name": self.name,
            "algo": self.algo,
            "env_id": self.env_id,
            "overrides": dict(self.overrides),
        }


@dataclass(frozen=True)
class TrialTask:
    """Everything a worker needs to run one trial (picklable, so it crosses process and node boundaries).

    ``reference_costs`` are MRAC's per-episode costs on each scenario (the scores' denominators).
    Test hooks: ``fail_attempts`` makes the first that many attempts raise :class:`InjectedFailure`;
    ``crash_attempts`` makes them end the worker process abruptly (``os._exit``), as a segfault would.
    """

    family: Family
    seed: int
    out: str
    scenarios: tuple[str, ...]
    episodes: int | None
    reference_costs: Mapping[str, Sequence[float] | None]
    attempt: int = 1
    fail_attempts: int = 0
    crash_attempts: int = 0

    @property
    def trial_id(self) -> str:
        """``<algo>-<hash>-seed<k>``, the trial's folder name."""
        return f"{self.family.family_id}-seed{self.seed}"

    @property
    def directory(self) -> Path:
        """``<out>/trials/<trial_id>``: the run directory and its ``trial.json``."""
        return Path(self.out) / "trials" / self.trial_id


def _now() -> str:
    return dt.datetime.now(dt.timezone.utc).replace(microsecond=0).isoformat()


def read_trial(directory: Path) -> dict[str, Any] | None:
    """The ``trial.json`` of a trial directory, or None if there is none (or it cannot be read)."""
    path = directory / TRIAL_FILE
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def trial_is_done(directory: Path) -> bool:
    """True if ``trial.json`` says the trial finished (training and evaluation)."""
    record = read_trial(directory)
    return record is not None and record.get("status") == "done"


def _write(directory: Path, record: dict[str, Any]) -> None:
    from eval.atomic import write_json

    write_json(directory / TRIAL_FILE, record)


def _clear_partial_run(directory: Path) -> None:
    """Remove what an unfinished training run left (checkpoints, logs), keeping ``trial.json``.

    A retry trains from scratch with the same seed rather than resuming a checkpoint, so a retried
    trial gives the same model as one that never failed.
    """
    for child in directory.iterdir():
        if child.name == TRIAL_FILE:
            continue
        if child.is_dir():
            shutil.rmtree(child)
        else:
            child.unlink()


def run_trial(task: TrialTask) -> dict[str, Any]:
    """Train (unless ``run.json`` shows a finished run) and evaluate one trial; returns its record.

    Never raises for a failure of the trial itself: the exception and its traceback go into the
    record (``status: "failed"``) and ``trial.json``, and the sweep decides on the retry.
    """
    from sweep.grid import Cell, evaluate_agent, init_worker, scores_from_costs

    init_worker()
    directory = task.directory
    directory.mkdir(parents=True, exist_ok=True)
    previous = read_trial(directory) or {}
    attempts = list(previous.get("attempts", []))
    attempt: dict[str, Any] = {"attempt": task.attempt, "started_utc": _now(), "status": "running"}
    record: dict[str, Any] = {
        "schema_version": TRIAL_SCHEMA_VERSION,
        "trial_id": task.trial_id,
        **{k: v for k, v in task.family.to_dict().items() if k != "name"},
        "family_name": task.family.name,
        "seed": task.seed,
        "status": "running",
        "attempts": [*attempts, attempt],
        "scenarios": list(task.scenarios),
        "episodes_per_condition": task.episodes,
    }
    _write(directory, record)
    if task.attempt <= task.crash_attempts:
        os._exit(70)  # test hook: the worker dies without a word, leaving trial.json "running"
    try:
        if task.attempt <= task.fail_attempts:
            raise InjectedFailure(f"injected failure of {task.trial_id}, attempt {task.attempt} (test hook)")
        cfg = task.family.config()
        trained = (directory / "run.json").is_file() and (directory / "model.zip").is_file()
        started = time.perf_counter()
        if not trained:
            from train.checkpoints import latest_checkpoint
            from train.cli import train

            # An interrupted attempt (Ctrl-C) resumes from its checkpoint; a failed one retrains from scratch.
            found = latest_checkpoint(directory)
            resume = bool(attempts) and attempts[-1].get("status") == "interrupted" and found is not None
            if not resume:
                _clear_partial_run(directory)
            attempt["resumed_from_steps"] = found[1] if resume and found is not None else 0
            _write(directory, record)
            train(
                cfg,
                directory,
                task.seed,
                resume=resume,
                progress_bar=False,
                command=f"segway-sweep trial {task.trial_id}",
                resume_hint="run the same segway-sweep command again to resume",
            )
        train_wall = time.perf_counter() - started
        started = time.perf_counter()
        from agents.sb3_agent import SB3Agent

        agent = SB3Agent.load(directory, name=task.trial_id)
        evaluation: dict[str, Any] = {}
        costs: dict[str, list[float] | None] = {}
        for name in task.scenarios:
            result = evaluate_agent(agent, Cell(str(directory), name, task.episodes))
            costs[name] = None if result.costs is None else list(result.costs)
            evaluation[name] = {"costs": costs[name], "falls": result.falls, "reason": result.reason}
        per, overall = scores_from_costs(costs, task.reference_costs)
        for name, entry in evaluation.items():
            entry["score"] = per.get(name)
        run = json.loads((directory / "run.json").read_text())
        attempt.update(status="done", finished_utc=_now())
        record.update(
            status="done",
            score=overall,
            evaluation=evaluation,
            timesteps=run.get("timesteps"),
            train_wall_s=round(float(run.get("wall_seconds", 0.0)), 2),
            trained_this_attempt=not trained,
            attempt_train_wall_s=round(train_wall, 2),
            eval_wall_s=round(time.perf_counter() - started, 2),
            commit=run.get("commit"),
        )
    except KeyboardInterrupt:  # Ctrl-C: train saved a checkpoint; the next run of the sweep resumes it
        from train.checkpoints import latest_checkpoint

        found = latest_checkpoint(directory)
        attempt.update(status="interrupted", finished_utc=_now(), checkpoint_steps=found[1] if found else None)
        record.update(status="interrupted")
        _write(directory, record)
        raise
    except Exception as exc:  # a crashing trial is recorded and retried by the sweep, never dropped
        attempt.update(
            status="failed",
            finished_utc=_now(),
            error=f"{type(exc).__name__}: {exc}",
            traceback=traceback.format_exc(),
        )
        record.update(status="failed", error=attempt["error"])
    _write(directory, record)
    return record
