"""Run a sweep: the MRAC reference and the baselines as an evaluation grid, then every trial, with one retry.

Backends: ``inline`` (this process, for debugging), ``local`` (a ``spawn`` process pool sized to
the cores, one torch thread per worker) and ``ray`` (training trials through Ray Tune, one CPU
each; the evaluation grid as Ray tasks). All three run the same functions on the same seeds and
so give the same ``trial.json`` contents and the same aggregate.

Faults: a trial that raises (or whose worker dies) is reported and retried once in a second round
(``retries``); one that fails again is ``failed`` in its ``trial.json`` and in the report, never
dropped. Ctrl-C stops the running trials at their next safe point, each saving a checkpoint
(``trial.json`` says ``interrupted``), and starts no other. Run again with the same arguments, the
sweep skips every trial whose ``trial.json`` says ``done`` for the same scenarios and episodes,
only evaluates one whose training finished (``run.json``), and resumes an interrupted one from its
checkpoint (a failed one retrains from scratch, so a retry gives the model a clean run would).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Literal

from sweep.grid import CellResult, ensure_ray, evaluate_grid, init_worker, require_ray
from sweep.trials import Family, TrialTask, read_trial, run_trial

__all__ = ["SweepResult", "SweepSpec", "run_sweep"]

Backend = Literal["inline", "local", "ray"]


@dataclass(frozen=True)
class SweepSpec:
    """What to run: families × seeds, scored on ``scenarios`` with ``episodes`` seeds per condition.

    ``baselines`` are registered (classical) agents scored beside the families on the same
    scenarios; the reference agent (MRAC) is always evaluated, since every score needs it.
    """

    families: tuple[Family, ...]
    seeds: tuple[int, ...]
    scenarios: tuple[str, ...]
    episodes: int | None = None
    baselines: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.families:
            raise ValueError("families must not be empty: give at least one algorithm (--algos ppo) or --zoo")
        if not self.seeds:
            raise ValueError("seeds must not be empty: give at least one seed (--seeds 0 1 2)")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct, got {list(self.seeds)}")
        from train.hyperparam_checks import as_integer

        for seed in self.seeds:  # numpy integers are integers, booleans are not
            n = as_integer(seed)
            if n is None or not 0 <= n < 2**32 or isinstance(seed, float):
                raise ValueError(f"seeds must be integers in [0, 2**32 - 1], got {seed!r}; pass e.g. --seeds 0 1 2")
        object.__setattr__(self, "seeds", tuple(int(seed) for seed in self.seeds))  # plain ints: JSON-safe
        if not self.scenarios:
            raise ValueError("scenarios must not be empty (--scenarios step push ...)")
        if self.episodes is not None and not (isinstance(self.episodes, int) and self.episodes >= 1):
            raise ValueError(f"episodes must be an integer >= 1 (seeds per condition) or None, got {self.episodes!r}")
        ids = [f.family_id for f in self.families]
        if len(set(ids)) != len(ids):
            raise ValueError(f"two families have the same algorithm, env and overrides: {ids}")

    def validate(self) -> None:
        """Build every family's config and look up every scenario (bad input fails before any work)."""
        from eval.scenarios import get_scenario

        for family in self.families:
            family.config()
        from eval.registry import resolve_agent

        for name in self.scenarios:
            get_scenario(name)
        for agent in self.baselines:
            resolve_agent(agent)  # a misspelt baseline fails here, with "Did you mean"


@dataclass
class SweepResult:
    """The records of every trial (in spec order), the reference and baseline cells, and timings."""

    spec: SweepSpec
    records: list[dict[str, Any]]
    cells: dict[tuple[str, str], CellResult]
    skipped: list[str] = field(default_factory=list)
    ran: list[str] = field(default_factory=list)
    wall_seconds: float = 0.0
    trials_wall_seconds: float = 0.0

    @property
    def failed(self) -> list[str]:
        """Ids of the trials that failed every attempt."""
        return [r["trial_id"] for r in self.records if r.get("status") != "done"]


def _is_current(record: Mapping[str, Any] | None, spec: SweepSpec) -> bool:
    return (
        record is not None
        and record.get("status") == "done"
        and list(record.get("scenarios", [])) == list(spec.scenarios)
        and record.get("episodes_per_condition") == spec.episodes
    )


def _check_trained_config(family: Family, directory: Path) -> None:
    """A finished run in the trial's folder must have been trained with the family's current config.

    The folder name hashes the overrides only, so an edit of ``train/hyperparams/<algo>.yml``
    between an interrupted sweep and its resumption would otherwise mix two configurations in one
    family.
    """
    import yaml

    path = directory / "config.yaml"
    if not ((directory / "run.json").is_file() and path.is_file()):
        return
    saved = yaml.safe_load(path.read_text())
    current = yaml.safe_load(yaml.safe_dump(family.config().to_dict(), sort_keys=False))
    if saved != current:
        changed = sorted(k for k in set(saved) | set(current) if saved.get(k) != current.get(k))
        raise ValueError(
            f"{directory} was trained with a different configuration than {family.name} has now "
            f"(fields {changed} differ; was train/hyperparams/{family.algo}.yml edited?); "
            "resume with the old configuration or start the sweep in a new --out folder"
        )


def _failed_record(task: TrialTask, exc: BaseException) -> dict[str, Any]:
    """The record of a trial whose worker died before it could write one."""
    previous = read_trial(task.directory) or {}
    error = f"{type(exc).__name__}: {exc}"
    attempts = [a for a in previous.get("attempts", []) if a.get("attempt") != task.attempt]
    record = {
        **previous,
        "trial_id": task.trial_id,
        "seed": task.seed,
        **{k: v for k, v in task.family.to_dict().items() if k != "name"},
        "family_name": task.family.name,
        "status": "failed",
        "error": error,
        "attempts": [*attempts, {"attempt": task.attempt, "status": "failed", "error": f"worker lost: {error}"}],
        "scenarios": list(task.scenarios),
        "episodes_per_condition": task.episodes,
    }
    from eval.atomic import write_json

    task.directory.mkdir(parents=True, exist_ok=True)
    write_json(task.directory / "trial.json", record)
    return record


def _run_local(tasks: Sequence[TrialTask], workers: int, log: Callable[[str], None]) -> list[dict[str, Any]]:
    out: dict[int, dict[str, Any]] = {}
    size = max(1, min(workers, len(tasks)))
    with ProcessPoolExecutor(size, mp_context=get_context("spawn"), initializer=init_worker) as pool:
        futures = {pool.submit(run_trial, t): i for i, t in enumerate(tasks)}
        try:
            for future in as_completed(futures):
                i = futures[future]
                try:
                    out[i] = future.result()
                except Exception as exc:  # BrokenProcessPool and the like: the worker died
                    out[i] = _failed_record(tasks[i], exc)
                log(_line(out[i]))
        except KeyboardInterrupt:  # Ctrl-C reached the workers too: let them save, start no other trial
            pool.shutdown(wait=True, cancel_futures=True)
            raise
    return [out[i] for i in range(len(tasks))]


def _tune_trainable(config: dict[str, Any], tasks: Sequence[TrialTask]) -> None:
    """A Ray Tune function trainable: one trial, its record reported as the final result.

    Tune calls function trainables in a thread, where ``train.cli.train`` cannot install its
    SIGTERM handler (``signal`` works only in the main thread), so the trial runs in a child
    process on the CPU Tune reserved; a child that dies gives a ``failed`` record, not a lost trial.
    """
    from ray import tune

    task = tasks[int(config["index"])]
    try:
        with ProcessPoolExecutor(1, mp_context=get_context("spawn"), initializer=init_worker) as pool:
            record = pool.submit(run_trial, task).result()
    except Exception as exc:
        record = _failed_record(task, exc)
    score = record.get("score")
    tune.report(
        {"status": record["status"], "score": float("nan") if score is None else score, "record": json.dumps(record)}
    )


def _run_ray(tasks: Sequence[TrialTask], out: Path, log: Callable[[str], None]) -> list[dict[str, Any]]:
    require_ray()
    from ray import tune

    # Ray >= 2.40 has RunConfig in ray.tune; older 2.x releases in ray.train.
    run_config_cls: Any = getattr(tune, "RunConfig", None)
    if run_config_cls is None:
        import ray.train

        run_config_cls = ray.train.RunConfig

    tuner = tune.Tuner(
        tune.with_resources(tune.with_parameters(_tune_trainable, tasks=list(tasks)), {"cpu": 1}),
        param_space={"index": tune.grid_search(list(range(len(tasks))))},
        run_config=run_config_cls(
            name=f"tune-{int(time.time())}", storage_path=str((out / "ray_tune").resolve()), verbose=0
        ),
    )
    results = tuner.fit()
    records: dict[int, dict[str, Any]] = {}
    from eval.atomic import write_json

    for k in range(len(results)):
        result = results[k]
        config = result.config or {}
        if "index" not in config:
            continue  # cannot tell which trial it was: reported as lost below
        i = int(config["index"])
        metrics = result.metrics or {}
        if result.error is not None or "record" not in metrics:
            records[i] = _failed_record(tasks[i], result.error or RuntimeError("the trial reported no result"))
        else:
            records[i] = json.loads(metrics["record"])
            # On a cluster without a shared file system the worker wrote its trial.json on its own node.
            write_json(tasks[i].directory / "trial.json", records[i])
        log(_line(records[i]))
    for i, task in enumerate(tasks):
        if i not in records:
            records[i] = _failed_record(task, RuntimeError("Ray Tune returned no result for this trial"))
            log(_line(records[i]))
    return [records[i] for i in range(len(tasks))]


def _line(record: Mapping[str, Any]) -> str:
    if record.get("status") == "done":
        score = record.get("score")
        return (
            f"  {record['trial_id']}: done, score {score:.3f}" if score is not None else f"  {record['trial_id']}: done"
        )
    return f"  {record['trial_id']}: FAILED ({record.get('error')})"


def run_sweep(
    spec: SweepSpec,
    out: str | os.PathLike[str],
    backend: Backend = "local",
    workers: int | None = None,
    address: str | None = None,
    retries: int = 1,
    inject_failures: Mapping[str, int] | None = None,
    inject_crashes: Mapping[str, int] | None = None,
    log: Callable[[str], None] | None = None,
) -> SweepResult:
    """Run (or resume) ``spec`` into ``out``; returns the records of every trial.

    Parameters
    ----------
    spec : SweepSpec
        Families, seeds, scenarios, episodes, baselines.
    out : path
        Sweep folder; trials go to ``out/trials/<algo>-<hash>-seed<k>/``.
    backend : {"local", "ray", "inline"}
        Where the work runs (module docstring).
    workers : int, optional
        Local pool size (default ``os.cpu_count()``); also the CPUs of a Ray instance started here.
    address : str, optional
        Ray cluster address (``ray://head:10001`` or ``auto``); default: a local Ray instance.
    retries : int
        Extra rounds for trials that failed (default 1: a failed trial is retried once).
    inject_failures : mapping trial id -> int, optional
        Test hook: the first that many attempts of the trial raise.
    inject_crashes : mapping trial id -> int, optional
        Test hook: the first that many attempts of the trial kill their worker process
        (``local`` and ``ray`` backends only; ``inline`` would end this process).
    log : callable, optional
        Receives progress lines (default: none).
    """
    if backend not in ("inline", "local", "ray"):
        raise ValueError(f"backend must be 'local', 'ray' or 'inline', got {backend!r}")
    if not (isinstance(retries, int) and retries >= 0):
        raise ValueError(f"retries must be an integer >= 0, got {retries!r}")
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be an integer >= 1 (processes), got {workers!r}")
    crashes = dict(inject_crashes or {})
    if crashes and backend == "inline":
        raise ValueError("inject_crashes needs a worker process to kill: use backend 'local' or 'ray', not 'inline'")
    say = log or (lambda _line: None)
    spec.validate()
    started = time.perf_counter()
    if backend == "ray":
        ensure_ray(address, num_cpus=workers)  # before any file is written: a missing Ray fails cleanly
    root = Path(out).resolve()
    (root / "trials").mkdir(parents=True, exist_ok=True)
    n_workers = workers or os.cpu_count() or 1
    for family in spec.families:
        for seed in spec.seeds:
            _check_trained_config(family, root / "trials" / f"{family.family_id}-seed{seed}")
    from eval.registry import REFERENCE_AGENT

    agents = list(dict.fromkeys([REFERENCE_AGENT, *spec.baselines]))
    say(f"evaluating {', '.join(agents)} on {len(spec.scenarios)} scenarios ({backend})")
    cells = evaluate_grid(agents, spec.scenarios, spec.episodes, backend=backend, workers=n_workers)
    reference = {s: (None if (c := cells[(REFERENCE_AGENT, s)].costs) is None else list(c)) for s in spec.scenarios}
    hooks = dict(inject_failures or {})
    tasks = [
        TrialTask(f, seed, str(root), spec.scenarios, spec.episodes, reference)
        for f in spec.families
        for seed in spec.seeds
    ]
    records: dict[str, dict[str, Any]] = {}
    skipped = []
    pending = []
    for task in tasks:
        record = read_trial(task.directory)
        if record is not None and _is_current(record, spec):
            records[task.trial_id] = record
            skipped.append(task.trial_id)
        else:
            pending.append(task)
    if skipped:
        say(f"resuming: {len(skipped)} trial(s) already done, {len(pending)} to run")
    ran = [t.trial_id for t in pending]
    trials_started = time.perf_counter()
    for round_ in range(retries + 1):
        if not pending:
            break
        if round_:
            say(f"retrying {len(pending)} failed trial(s): {', '.join(t.trial_id for t in pending)}")
        numbered = []
        for task in pending:
            previous = read_trial(task.directory) or {}
            numbered.append(
                replace(
                    task,
                    attempt=len(previous.get("attempts", [])) + 1,
                    fail_attempts=hooks.get(task.trial_id, 0),
                    crash_attempts=crashes.get(task.trial_id, 0),
                )
            )
        say(f"running {len(numbered)} trial(s) on {backend}")
        if backend == "inline":
            results = []
            for task in numbered:
                results.append(run_trial(task))
                say(_line(results[-1]))
        elif backend == "local":
            results = _run_local(numbered, n_workers, say)
        else:
            results = _run_ray(numbered, root, say)
        for task, record in zip(numbered, results, strict=True):
            records[task.trial_id] = record
        pending = [t for t, r in zip(pending, results, strict=True) if r.get("status") != "done"]
    trials_wall = time.perf_counter() - trials_started
    ordered = [records[t.trial_id] for t in tasks]
    return SweepResult(spec, ordered, cells, skipped, ran, time.perf_counter() - started, trials_wall)
