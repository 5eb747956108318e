"""The search loop of ARS (Mania et al. 2018, Algorithm 2, V2-t): :func:`train_ars` for one seed, :func:`train_seeds`."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from agents.linear_policy import POLICY_FILE, LinearPolicyAgent, feature_dim, position_entries
from segway_env.randomisation import VALIDATION_SEED
from train.ars.config import ARSConfig, FloatArray, episode_objective
from train.ars.episodes import draw_scenario, episode_costs
from train.ars.state import CHECKPOINT_FILE, config_json, saved_state
from train.artefacts import git_commit, write_json_atomic
from train.interrupt import deferred_interrupts, stop_requested

__all__ = ["log_line", "train_ars", "train_seeds"]


def log_line(line: str) -> None:
    """Print a progress line to stderr at once."""
    print(line, file=sys.stderr, flush=True)


def train_ars(cfg: ARSConfig, seed: int, out: Path, log: Any = print, resume: bool = False) -> dict[str, Any]:
    """One ARS run into ``out`` (``linear_policy.json``, ``run.json``, ``curve.json``); returns ``run.json``.

    After every iteration the search's whole state (weights, scale, moments, best checkpoint,
    generator state, curve) is written atomically to ``checkpoint.json``, and the best policy so far
    to ``linear_policy.json``: an interrupted run keeps both, and ``resume=True`` continues it with
    the numbers an uninterrupted run would have drawn. ``checkpoint.json`` is removed once
    ``run.json`` is written.
    """
    saved = saved_state(out, cfg, seed, resume)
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
        costs, pop, steps = episode_costs(candidates, scenario, cfg.episodes, scale, cfg)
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
            val, _, _ = episode_costs(theta[None], validation, cfg.validation_episodes, scale, cfg)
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
            "config": config_json(cfg),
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


def train_seeds(
    cfg: ARSConfig, seeds: list[int], out: Path, resume: bool = False, log: Callable[[str], None] = log_line
) -> list[Path]:
    """Train one run per seed into ``out/seed<k>/`` (finished ones are skipped); returns every seed's folder.

    Every seed's resume checks (:func:`train.ars.state.saved_state`) run before any seed trains, so
    a bad ``--resume`` fails at once (``FileExistsError`` or ``ValueError``). Ctrl-C or SIGTERM stops
    after the current iteration's checkpoint, logs what was kept and raises ``KeyboardInterrupt``.
    """
    runs = [out / f"seed{s}" for s in seeds]
    todo = []
    for s, run_dir in zip(seeds, runs, strict=True):
        if (run_dir / "run.json").is_file():
            log(f"seed {s}: finished before, skipped")
        else:
            todo.append((s, run_dir, resume and (run_dir / CHECKPOINT_FILE).is_file()))
    for s, run_dir, resumed in todo:
        saved_state(run_dir, cfg, s, resumed)
    for s, run_dir, resumed in todo:
        checkpoint = run_dir / CHECKPOINT_FILE
        try:
            with deferred_interrupts():  # a signal only sets a flag; the loop stops at an iteration's end
                train_ars(cfg, s, run_dir, log=log, resume=resumed)
        except KeyboardInterrupt:
            kept = f"{checkpoint} kept, continue with --resume" if checkpoint.is_file() else "no iteration finished"
            log(f"\nseed {s}: interrupted; {kept}")
            raise
    return runs
