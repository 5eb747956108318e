"""Self-contained SB3 model files: a ``model.zip`` that carries its run record and normalisation.

A model trained under ``VecNormalize`` acts on normalised observations; scored on raw ones it is a
different (and much worse) controller, and nothing in SB3's zip says which it needs. So every
model file ``segway-train`` writes (final model and checkpoints) also holds two members SB3
ignores on load:

- ``segway-gym/run.json``: ``{"algo", "env_id", "history", "normalize"}`` (a residual policy's
  also ``"residual"`` and ``"kind"``);
- ``segway-gym/vecnormalize.pkl``: the normalisation statistics (when ``normalize`` is true).

A file with them loads alone exactly as its run folder does (:func:`load_bundled`); a bare SB3
file without them is refused (the evaluator cannot tell whether it needs statistics) with the
command that adds them::

    python -m agents.bundle path/to/model.zip --algo ppo --env-id Segway-v0 --vecnormalize vecnormalize.pkl
    python -m agents.bundle path/to/model.zip --algo sac --env-id Segway-v0 --raw   # trained on raw observations
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["RUN_MEMBER", "STATS_MEMBER", "bundle_command", "bundled_run", "embed", "load_bundled", "main"]

RUN_MEMBER = "segway-gym/run.json"
STATS_MEMBER = "segway-gym/vecnormalize.pkl"
_RUN_KEYS = ("algo", "env_id", "history", "normalize", "seed", "residual", "kind")


def embed(model_zip: Path, run: Mapping[str, Any], vecnormalize: Path | None) -> None:
    """Write ``run``'s record (and the statistics file ``vecnormalize``) into ``model_zip``, atomically.

    ``run["normalize"]`` must agree with ``vecnormalize``: true with a file, false without.
    """
    from eval.atomic import atomic_path

    record = {k: run[k] for k in _RUN_KEYS if k in run}
    record["normalize"] = vecnormalize is not None
    if bool(run.get("normalize", record["normalize"])) != record["normalize"]:
        raise ValueError(
            f"run record says normalize={run.get('normalize')!r} but vecnormalize={vecnormalize}; "
            "give the statistics of a normalised model, or none for a model trained on raw observations"
        )
    with zipfile.ZipFile(model_zip) as source, atomic_path(model_zip) as tmp:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as target:
            for item in source.infolist():
                if not item.filename.startswith("segway-gym/"):
                    target.writestr(item, source.read(item.filename))
            target.writestr(RUN_MEMBER, json.dumps(record, indent=1) + "\n")
            if vecnormalize is not None:
                target.write(vecnormalize, STATS_MEMBER)


def bundled_run(model_zip: Path) -> dict[str, Any] | None:
    """The run record inside ``model_zip``, or ``None`` for a file without one."""
    with zipfile.ZipFile(model_zip) as archive:
        if RUN_MEMBER not in archive.namelist():
            return None
        return dict(json.loads(archive.read(RUN_MEMBER)))


def load_bundled(model_zip: Path, name: str | None = None) -> Any:
    """The :class:`agents.sb3_agent.SB3Agent` of a self-contained ``model_zip`` (its run folder, rebuilt)."""
    from agents.sb3_agent import AgentLoadError, SB3Agent

    run = bundled_run(model_zip)
    if run is None:
        raise AgentLoadError(f"{model_zip} carries no segway-gym run record; {bundle_command(model_zip)}")
    with tempfile.TemporaryDirectory() as tmp, zipfile.ZipFile(model_zip) as archive:
        folder = Path(tmp)
        shutil.copyfile(model_zip, folder / "model.zip")
        (folder / "run.json").write_text(json.dumps(run))
        if run.get("normalize"):
            if STATS_MEMBER not in archive.namelist():
                raise AgentLoadError(f"{model_zip}: its run record says normalize but it holds no {STATS_MEMBER}")
            (folder / "vecnormalize.pkl").write_bytes(archive.read(STATS_MEMBER))
        return SB3Agent.load(folder, name=name or model_zip.stem)


def bundle_command(model_zip: Path) -> str:
    """The advice for a bare model file: the commands that make it self-contained."""
    return (
        "a bare SB3 model does not say whether it needs observation-normalisation statistics, and scored "
        "without the ones it was trained with its numbers would be silently wrong. Load its run folder "
        "(model.zip, vecnormalize.pkl, run.json), or record what it needs in the file:\n"
        f"  python -m agents.bundle {model_zip} --algo ALGO --env-id Segway-v0 --vecnormalize path/to/vecnormalize.pkl\n"
        f"  python -m agents.bundle {model_zip} --algo ALGO --env-id Segway-v0 --raw   # trained on raw observations"
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.bundle", description=__doc__.split("\n\n")[0])
    p.add_argument("model", type=Path, help="the SB3 model.zip to make self-contained (rewritten in place)")
    p.add_argument("--algo", required=True, help="algorithm that trained it (ppo, sac, td3, recurrent_ppo)")
    p.add_argument("--env-id", required=True, help="env it was trained on (Segway-v0, SegwayMeasured-v0, ...-v1)")
    p.add_argument("--history", type=int, default=0, help="steps of observation history (default 0)")
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument("--vecnormalize", type=Path, help="its VecNormalize statistics (vecnormalize.pkl)")
    group.add_argument("--raw", action="store_true", help="it was trained on raw observations (no VecNormalize)")
    args = p.parse_args(argv)
    from agents.sb3_agent import AgentLoadError

    run = {"algo": args.algo, "env_id": args.env_id, "history": args.history, "normalize": not args.raw}
    from eval.atomic import atomic_path

    try:
        with atomic_path(args.model) as tmp:  # the file is replaced only once the result loads
            shutil.copyfile(args.model, tmp)
            embed(tmp, run, args.vecnormalize)
            agent = load_bundled(tmp, name=args.model.stem)  # proves algo, env and shapes agree
    except (AgentLoadError, ValueError, OSError, zipfile.BadZipFile) as exc:
        print(f"agents.bundle: error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.model}: self-contained ({agent.env_id}, normalize={run['normalize']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
