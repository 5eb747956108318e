"""``python -m train.ars``: augmented random search (Mania et al. 2018, ARS V2-t) of a linear ``-v1`` policy, batched.

Why: on this shared 2-core machine SB3's SAC ran at ~26 env steps/s and sb3-contrib's ARS at
~225 (one Python env step and one policy call per step); this search evaluates all its candidate
policies on the same episodes as rows of the evaluator's batched runner
(:func:`eval.runner.run_scenario`, native vector envs), so one iteration of ``2·n_delta·episodes``
ten-second episodes costs about a second of CPU. The objective is the evaluator's own ``J``
(falls charged as the board charges them), on *training* episodes only:

- every episode draws a disturbance family of the board (:func:`segway_env.randomisation.family_variants`),
  a rider mass uniform in 40–160 kg, a reference and maybe a large initial tilt
  (:class:`segway_env.formulation.TrainingReferences`), with a seed ``≥ 2**40`` (no scenario's);
- checkpoint choice: every ``validate_every`` iterations the current policy runs a validation set
  drawn the same way from :data:`segway_env.randomisation.VALIDATION_SEED` (seeds 3 000 000 + i);
  the best mean ``J`` there is the run's policy. The benchmark's scenarios play no part.

The policy is :class:`agents.linear_policy.LinearPolicyAgent`: ``a = clip(w · f / scale)`` on the
``-v1`` features ``f``; ``scale`` is the running standard deviation of ``f`` over the rollouts
(ARS V2), frozen at the end. ``--seeds 0 1 2`` trains one run per seed and ships the median seed
(by validation ``J``) to the zoo with every seed's board score in ``seeds.json``.

Example::

    python -m train.ars --seeds 0 1 2 --iterations 60 --out out/ars --name ars-linear
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from agents.linear_policy import POLICY_FILE, LinearPolicyAgent, check_memory, feature_dim, position_entries
from segway_env.formulation import TrainingReferences
from train.artefacts import git_commit, write_json_atomic
from train.interrupt import deferred_interrupts, stop_requested

__all__ = ["OBJECTIVES", "ARSConfig", "draw_scenario", "episode_objective", "main", "train_ars"]

FloatArray = NDArray[np.float64]

OBJECTIVES = ("log-J", "J")
"""``log-J``: the mean of ``ln J`` over a policy's episodes (the board's geometric-mean scale); ``J``: the mean ``J``."""
MIXES = ("variants", "board")
#: ``mix="board"``: each family's share of the board's ten default scenarios (nominal dynamics in step, sine,
#: square, mass-sweep and tilt; one scenario each for the others); a family's variants split its share.
BOARD_FAMILY_SHARES = {"nominal": 5.0, "push": 1.0, "noise": 1.0, "delay": 1.0, "saturation": 1.0, "mass-step": 1.0}


def episode_objective(costs: FloatArray, objective: str) -> FloatArray:
    """Per-policy objective (lower is better) of ``costs`` shaped ``(policies, episodes)``.

    The board scores an agent by the geometric mean of ``J_c(MRAC)/J_c(agent)`` over conditions, so on
    shared episodes minimising the mean of ``ln J`` is minimising ``−ln`` of that score up to a constant
    that no policy can change. The plain mean ``J`` lets the few most expensive episodes (falls, large
    tilts under a force limit) decide, and rewards a policy that is worse on most episodes.
    """
    if objective == "log-J":
        return np.asarray(np.log(np.maximum(costs, 1e-12)).mean(axis=1), dtype=np.float64)
    if objective == "J":
        return np.asarray(costs.mean(axis=1), dtype=np.float64)
    raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")


@dataclass(frozen=True)
class ARSConfig:
    """Search settings: ``n_delta`` directions, the ``n_top`` best kept, step ``learning_rate``, noise ``delta_std``.

    ``anneal``: both the step and the noise shrink geometrically from their values at the first
    iteration to ``anneal`` times them at the last (1.0: constant, as in Mania et al.).
    ``mix``: how episodes draw a disturbance family: ``"variants"``, each variant of
    :func:`segway_env.randomisation.family_variants` alike (as ``Segway-v1(randomise=True)``);
    ``"board"``, each family with :data:`BOARD_FAMILY_SHARES`. ``sine_omega``: the frequency range
    (rad/s) of training sines (:class:`segway_env.formulation.TrainingReferences`).
    ``position_feedback=False`` holds the weights on the absolute position at zero
    (:func:`agents.linear_policy.position_entries`), so a held reference is reached without
    steady-state error.
    """

    iterations: int = 60
    n_delta: int = 8
    n_top: int = 4
    learning_rate: float = 0.1
    delta_std: float = 0.1
    episodes: int = 6
    validation_episodes: int = 48
    validate_every: int = 5
    observe: Literal["state", "measured"] = "state"
    history: int = 0
    filters: tuple[float, ...] = ()
    objective: str = "log-J"
    anneal: float = 1.0
    mix: str = "variants"
    sine_omega: tuple[float, float] = (0.3, 1.5)
    position_feedback: bool = True

    def __post_init__(self) -> None:
        for name in ("iterations", "n_delta", "n_top", "episodes", "validation_episodes", "validate_every"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"ARSConfig.{name} must be an integer >= 1, got {v!r}")
        if self.observe not in ("state", "measured"):
            raise ValueError(f"ARSConfig.observe must be 'state' or 'measured', got {self.observe!r}")
        check_memory(self.history, self.filters)
        if self.mix not in MIXES:
            raise ValueError(f"ARSConfig.mix must be one of {MIXES}, got {self.mix!r}")
        TrainingReferences(sine_omega=self.sine_omega)  # validates the range, naming it
        if self.objective not in OBJECTIVES:
            raise ValueError(f"ARSConfig.objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.n_top > self.n_delta:
            raise ValueError(f"ARSConfig.n_top ({self.n_top}) must be <= n_delta ({self.n_delta})")
        for name in ("learning_rate", "delta_std"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"ARSConfig.{name} must be a finite number > 0, got {v!r}")
        if not (math.isfinite(self.anneal) and 0 < self.anneal <= 1):
            raise ValueError(f"ARSConfig.anneal must lie in (0, 1] (1: no annealing), got {self.anneal!r}")

    def factor(self, iteration: int) -> float:
        """The annealing factor of ``iteration`` (1-based): 1 at the first, ``anneal`` at the last."""
        return float(self.anneal ** ((iteration - 1) / max(self.iterations - 1, 1)))


def draw_scenario(
    rng: np.random.Generator,
    n: int,
    copies: int,
    name: str,
    seed: int | None = None,
    observe: Any = "state",
    mix: str = "variants",
    sine_omega: tuple[float, float] = (0.3, 1.5),
) -> Any:
    """A :class:`eval.scenarios.Scenario` of ``n`` drawn training episodes, each repeated ``copies`` times.

    Episode ``i`` of copy ``j`` is row ``j·n + i`` of the batched run (the runner keeps episode
    order). Seeds are ``seed + i`` if given (validation), else ``2**40`` plus a draw of ``rng``.
    ``mix`` and ``sine_omega`` as in :class:`ARSConfig`.
    """
    from eval.scenarios import EpisodeSpec, Scenario
    from segway_env.randomisation import CHILD_SEED_OFFSET, family_variants

    variants = family_variants(observe)
    if mix == "board":
        count = {f: sum(v[0] == f for v in variants) for f in BOARD_FAMILY_SHARES}
        weights = np.array([BOARD_FAMILY_SHARES[f] / count[f] for f, _ in variants])
    elif mix == "variants":
        weights = np.ones(len(variants))
    else:
        raise ValueError(f"mix must be one of {MIXES}, got {mix!r}")
    refs = TrainingReferences(sine_omega=sine_omega)
    draws = []
    for i in range(n):
        family, kwargs = variants[int(rng.choice(len(variants), p=weights / weights.sum()))]
        mass = float(rng.uniform(40.0, 160.0))
        reference, initial = refs.draw(rng)
        ep_seed = seed + i if seed is not None else CHILD_SEED_OFFSET + int(rng.integers(1 << 32))
        start = None if initial is None else (initial[0], initial[1], initial[2], initial[3])
        draws.append((family, kwargs, mass, reference, start, ep_seed))
    episodes = tuple(
        EpisodeSpec(
            seed=ep_seed,
            rider_mass=mass,
            reference=ref,
            condition=f"c{j} e{i} {fam}",
            initial_state=init,
            env_kwargs=kw,
        )
        for j in range(copies)
        for i, (fam, kw, mass, ref, init, ep_seed) in enumerate(draws)
    )
    return Scenario(
        name,
        1,
        "training episodes of train.ars (not a benchmark scenario)",
        episodes,
        duration=10.0,
        observes=(observe,),
    )


class _Population(LinearPolicyAgent):
    """One linear policy per row block: rows ``j·n … (j+1)·n − 1`` act with ``weights[j]``; logs feature moments."""

    def __init__(self, weights: FloatArray, n: int, scale: FloatArray, cfg: ARSConfig) -> None:
        super().__init__(
            np.repeat(weights, n, axis=0),
            scale,
            cfg.observe,
            "ars-population",
            cfg.history,
            cfg.filters,
        )
        self.count = 0
        self.total = np.zeros(len(scale))
        self.total_sq = np.zeros(len(scale))

    def act(self, features: NDArray[np.float64]) -> NDArray[np.float32]:
        self.count += len(features)
        self.total += features.sum(axis=0)
        self.total_sq += (features * features).sum(axis=0)
        a: NDArray[np.float32] = np.clip(np.sum((features / self.scale) * self.weights, axis=1), -1.0, 1.0).astype(
            np.float32
        )
        return a[:, None]


def _episode_costs(
    weights: FloatArray, scenario: Any, n: int, scale: FloatArray, cfg: ARSConfig
) -> tuple[FloatArray, _Population, int]:
    """``J`` of every policy's ``n`` episodes ``(policies, n)``, the population (for its moments) and the env steps."""
    from eval.runner import run_scenario

    pop = _Population(weights, n, scale, cfg)
    steps = [0]
    run = run_scenario(pop, scenario, progress=lambda k: steps.__setitem__(0, steps[0] + k))
    return np.asarray(run.costs, dtype=np.float64).reshape(len(weights), n), pop, steps[0]


#: The search's state after its last finished iteration, in each run folder until ``run.json`` is written.
CHECKPOINT_FILE = "checkpoint.json"


def _config_json(cfg: ARSConfig) -> dict[str, Any]:
    config: dict[str, Any] = json.loads(json.dumps(cfg.__dict__))  # tuples as lists, as read back
    return config


def _saved_state(out: Path, cfg: ARSConfig, seed: int, resume: bool) -> dict[str, Any] | None:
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
    config = _config_json(cfg)
    if saved["seed"] != seed or saved["config"] != config:
        diff = sorted(k for k in saved["config"] if saved["config"][k] != config.get(k))
        raise ValueError(
            f"--resume: {path} was written by seed {saved['seed']} with other settings ({', '.join(diff) or 'seed'} "
            "differ); resume with the run's own options or start it in another --out"
        )
    return saved


def train_ars(cfg: ARSConfig, seed: int, out: Path, log: Any = print, resume: bool = False) -> dict[str, Any]:
    """One ARS run into ``out`` (``linear_policy.json``, ``run.json``, ``curve.json``); returns ``run.json``.

    After every iteration the search's whole state (weights, scale, moments, best checkpoint,
    generator state, curve) is written atomically to ``checkpoint.json``, and the best policy so far
    to ``linear_policy.json``: an interrupted run keeps both, and ``resume=True`` continues it with
    the numbers an uninterrupted run would have drawn. ``checkpoint.json`` is removed once
    ``run.json`` is written.
    """
    from segway_env.randomisation import VALIDATION_SEED

    saved = _saved_state(out, cfg, seed, resume)
    out.mkdir(parents=True, exist_ok=True)
    path = out / CHECKPOINT_FILE
    rng = np.random.default_rng([seed, 2018])
    validation = draw_scenario(
        np.random.default_rng(VALIDATION_SEED),
        cfg.validation_episodes,
        1,
        "ars-validation",
        seed=VALIDATION_SEED,
        observe=cfg.observe,
        mix=cfg.mix,
        sine_omega=cfg.sine_omega,
    )
    dim = feature_dim(cfg.observe, cfg.history, cfg.filters)
    theta = np.zeros(dim)
    position = position_entries(cfg.observe, cfg.history, cfg.filters)
    searched = np.ones(dim) if cfg.position_feedback else (~position).astype(float)
    scale = np.ones(dim)
    moments = (0, np.zeros(dim), np.zeros(dim))
    wall0, cpu0 = time.perf_counter(), time.process_time()
    env_steps, first = 0, 1
    curve: list[dict[str, Any]] = []
    best: tuple[float, FloatArray, FloatArray, int, float] = (math.inf, theta.copy(), scale.copy(), 0, math.inf)
    if saved is not None:
        theta, scale = np.array(saved["theta"]), np.array(saved["scale"])
        moments = (saved["moments"][0], np.array(saved["moments"][1]), np.array(saved["moments"][2]))
        b = saved["best"]
        best = (b[0], np.array(b[1]), np.array(b[2]), b[3], b[4])
        env_steps, curve, first = saved["env_steps"], saved["curve"], saved["iteration"] + 1
        rng.bit_generator.state = saved["rng"]
        wall0, cpu0 = wall0 - saved["wall_seconds"], cpu0 - saved["cpu_seconds"]
        log(f"seed {seed}: resumed after iteration {saved['iteration']} of {cfg.iterations}")
    for it in range(first, cfg.iterations + 1):
        deltas = rng.standard_normal((cfg.n_delta, dim)) * searched
        noise, step = cfg.delta_std * cfg.factor(it), cfg.learning_rate * cfg.factor(it)
        candidates = np.concatenate([theta + noise * deltas, theta - noise * deltas])
        scenario = draw_scenario(
            rng, cfg.episodes, 2 * cfg.n_delta, "ars-train", observe=cfg.observe, mix=cfg.mix, sine_omega=cfg.sine_omega
        )
        costs, pop, steps = _episode_costs(candidates, scenario, cfg.episodes, scale, cfg)
        env_steps += steps
        returns = -episode_objective(costs, cfg.objective)
        plus, minus = returns[: cfg.n_delta], returns[cfg.n_delta :]
        top = np.argsort(-np.maximum(plus, minus))[: cfg.n_top]
        sigma = float(np.std(np.concatenate([plus[top], minus[top]]))) or 1.0
        theta = theta + step / (cfg.n_top * sigma) * ((plus[top] - minus[top]) @ deltas[top])
        count, total, total_sq = moments[0] + pop.count, moments[1] + pop.total, moments[2] + pop.total_sq
        moments = (count, total, total_sq)
        var = total_sq / count - (total / count) ** 2
        # The policy acts on f / scale; rescale theta with it so the policy itself is unchanged.
        new_scale = np.sqrt(np.maximum(var, 1e-4))
        theta = theta * new_scale / scale
        scale = new_scale
        row: dict[str, Any] = {
            "iteration": it,
            "env_steps": env_steps,
            "wall_minutes": (time.perf_counter() - wall0) / 60.0,
            "cpu_minutes": (time.process_time() - cpu0) / 60.0,
            "train_mean_J": float(costs.mean()),
            "train_objective": float(-returns.mean()),
        }
        if it % cfg.validate_every == 0 or it == cfg.iterations:
            val, _, _ = _episode_costs(theta[None], validation, cfg.validation_episodes, scale, cfg)
            row["validation_J"] = float(val.mean())
            row["validation_objective"] = float(episode_objective(val, cfg.objective)[0])
            if row["validation_objective"] < best[0]:
                best = (row["validation_objective"], theta.copy(), scale.copy(), it, row["validation_J"])
                agent = LinearPolicyAgent(best[1], best[2], cfg.observe, out.name, cfg.history, cfg.filters)
                write_json_atomic(out / POLICY_FILE, agent.to_dict())
        curve.append(row)
        log(
            f"seed {seed} it {it}: train {cfg.objective} {row['train_objective']:.3f}"
            + (
                f", validation {cfg.objective} {row['validation_objective']:.3f} (mean J {row['validation_J']:.2f})"
                if "validation_J" in row
                else ""
            )
        )
        write_json_atomic(out / "curve.json", curve)
        state = {
            "config": _config_json(cfg),
            "seed": seed,
            "iteration": it,
            "theta": theta.tolist(),
            "scale": scale.tolist(),
            "moments": [moments[0], moments[1].tolist(), moments[2].tolist()],
            "best": [best[0], best[1].tolist(), best[2].tolist(), best[3], best[4]],
            "env_steps": env_steps,
            "curve": curve,
            "rng": rng.bit_generator.state,
            "wall_seconds": time.perf_counter() - wall0,
            "cpu_seconds": time.process_time() - cpu0,
        }
        write_json_atomic(path, state)
        if stop_requested():  # Ctrl-C / SIGTERM (train.interrupt): stop after the iteration's checkpoint
            raise KeyboardInterrupt
    agent = LinearPolicyAgent(best[1], best[2], cfg.observe, out.name, cfg.history, cfg.filters)
    write_json_atomic(out / POLICY_FILE, agent.to_dict())
    run = {
        "algo": "ars-linear",
        "env_id": "Segway-v1" if cfg.observe == "state" else "SegwayMeasured-v1",
        "seed": seed,
        "config": cfg.__dict__,
        "iterations": cfg.iterations,
        "timesteps": env_steps,
        "selected_iteration": best[3],
        "objective": cfg.objective,
        "validation_objective": best[0],
        "validation_J": best[4],
        "wall_seconds": round(time.perf_counter() - wall0, 1),
        "cpu_seconds": round(time.process_time() - cpu0, 1),
        "commit": git_commit(),
    }
    write_json_atomic(out / "run.json", run)
    path.unlink(missing_ok=True)
    return run


def ship_ars(name: str, runs: list[Path], zoo_dir: Path, board_episodes: int | None = None, scenarios: tuple[str, ...] | None = None) -> dict[str, Any]:  # fmt: skip
    """Ship the median seed by validation objective to ``zoo_dir/name``; the other seeds go to ``seeds/seed<k>/``.

    ``seeds.json`` keeps every seed's run and board row at shipping time; the leaderboard scores
    the other seeds again beside the shipped one (:mod:`eval.seeds`).
    """
    import shutil

    from eval.leaderboard import run_leaderboard
    from eval.scenarios import SCENARIO_NAMES
    from train.ship import median_seed, plot_seed_curves
    from train.zoo import write_evaluation

    loaded = {f"seed {json.loads((r / 'run.json').read_text())['seed']}": r for r in runs}
    runs_json = {k: json.loads((r / "run.json").read_text()) for k, r in loaded.items()}
    shipped = median_seed({k: -float(v["validation_objective"]) for k, v in runs_json.items()})
    agents = [LinearPolicyAgent.load(r, name=f"{name} ({k})") for k, r in loaded.items()]
    board = run_leaderboard(
        agents, scenarios or SCENARIO_NAMES, episodes=board_episodes, frequency=False, progress=False
    )
    rows = {row["agent"]: row for row in board.document["rows"]}
    target = zoo_dir / name
    target.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(target / "seeds", ignore_errors=True)
    for k, r in loaded.items():
        dest = target if k == shipped else target / "seeds" / f"seed{runs_json[k]['seed']}"
        dest.mkdir(parents=True, exist_ok=True)
        for file in ("run.json", POLICY_FILE, "curve.json"):
            shutil.copy2(r / file, dest / file)
    curves = {}
    for k, r in loaded.items():
        pts = [p for p in json.loads((r / "curve.json").read_text()) if "validation_objective" in p]
        curves[k] = [
            {"timesteps": p["env_steps"], "mean_return": -p["validation_objective"], "wall_minutes": p["cpu_minutes"]}
            for p in pts
        ]
    plot_seed_curves(
        curves,
        target / "training_curve.png",
        f"{name}: ARS, linear policy on {runs_json[shipped]['env_id']}",
        ylabel=(
            f"−({runs_json[shipped]['objective']}) on the validation set "
            f"({runs_json[shipped]['config']['validation_episodes']} episodes)"
        ),
        time_label="CPU minutes of the training process",
    )
    seeds = {k: {"run": runs_json[k], "board": rows[f"{name} ({k})"]} for k in loaded}
    document = {"shipped": shipped, "seeds": seeds, "mrac": rows.get("mrac"), "manifest": board.document["manifest"]}
    write_json_atomic(target / "seeds.json", document)
    write_evaluation(
        target, {**rows[f"{name} ({shipped})"], "agent": name}, int(runs_json[shipped]["timesteps"]), board
    )
    return document


def _log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m train.ars", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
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
    args = p.parse_args(argv)
    try:
        cfg = ARSConfig(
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
    except ValueError as exc:
        print(f"train.ars: error: {exc}", file=sys.stderr)
        return 2
    runs = [args.out / f"seed{s}" for s in args.seeds]
    if not args.ship_only:
        todo = []
        for s, run_dir in zip(args.seeds, runs, strict=True):
            if (run_dir / "run.json").is_file():
                print(f"seed {s}: finished before, skipped", file=sys.stderr)
            else:
                todo.append((s, run_dir, args.resume and (run_dir / CHECKPOINT_FILE).is_file()))
        try:  # train_ars's own checks, for every seed before any trains
            for s, run_dir, resume in todo:
                _saved_state(run_dir, cfg, s, resume)
        except (FileExistsError, ValueError) as exc:
            print(f"train.ars: error: {exc}", file=sys.stderr)
            return 2
        for s, run_dir, resume in todo:
            checkpoint = run_dir / CHECKPOINT_FILE
            try:
                with deferred_interrupts():  # a signal only sets a flag; the loop stops at an iteration's end
                    train_ars(cfg, s, run_dir, log=_log, resume=resume)
            except KeyboardInterrupt:
                kept = f"{checkpoint} kept, continue with --resume" if checkpoint.is_file() else "no iteration finished"
                print(f"\nseed {s}: interrupted; {kept}", file=sys.stderr)
                return 130
    if args.name:
        from agents.zoo import ZOO_DIR

        doc = ship_ars(args.name, runs, ZOO_DIR)
        for k, v in doc["seeds"].items():
            run = v["run"]
            print(
                f"{k}: validation {run['objective']} {run['validation_objective']:.3f}, board score {v['board']['score']}"
            )
        print(f"shipped {doc['shipped']} as {args.name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
