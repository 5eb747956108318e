"""The resumable state of an ARS run: ``checkpoint.json`` in its folder until ``run.json`` is written."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from train.ars.config import ARSConfig

__all__ = ["CHECKPOINT_FILE", "config_json", "saved_state"]

#: The search's state after its last finished iteration, in each run folder until ``run.json`` is written.
CHECKPOINT_FILE = "checkpoint.json"


def config_json(cfg: ARSConfig) -> dict[str, Any]:
    config: dict[str, Any] = json.loads(json.dumps(cfg.__dict__))  # tuples as lists, as read back
    return config


def saved_state(out: Path, cfg: ARSConfig, seed: int, resume: bool) -> dict[str, Any] | None:
    """The state of the interrupted run in ``out`` to resume (``None``: start afresh), after the checks.

    Refused: a checkpoint without ``resume`` (it would be overwritten), ``resume`` without one, and a
    checkpoint written by another seed or with other settings.
    """
    path = out / CHECKPOINT_FILE
    if not resume:
        if path.is_file():
            raise FileExistsError(
                f"{out} holds an interrupted run ({CHECKPOINT_FILE}); pass --resume to continue it or choose another --out"
            )
        return None
    if not path.is_file():
        raise FileNotFoundError(f"--resume: no {CHECKPOINT_FILE} in {out}; start the run without --resume")
    saved: dict[str, Any] = json.loads(path.read_text())
    config = config_json(cfg)
    if saved["seed"] != seed or saved["config"] != config:
        diff = sorted(k for k in saved["config"] if saved["config"][k] != config.get(k))
        raise ValueError(
            f"--resume: {path} was written by seed {saved['seed']} with other settings ({', '.join(diff) or 'seed'} "
            "differ); resume with the run's own options or start it in another --out"
        )
    return saved
