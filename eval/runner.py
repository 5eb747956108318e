"""Run an agent on a scenario: every episode in lockstep, one batched ``predict`` per control period.

One :class:`segway_env.SegwayEnv` per episode is built with ``gym.make`` (so the registered id,
its version and its time limit are what is scored), reset with the episode's own seed and options,
and all are stepped together: the agent sees the stacked observations ``(n_episodes, obs_dim)``
with ``episode_start`` true on the first period only. A finished episode's row keeps its last
observation and its actions are ignored, so stateful agents keep their per-row memory aligned.
Actions are requested with ``deterministic=True``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import segway_env
from eval.metrics import Trajectory, episode_metrics
from eval.registry import ENV_IDS, agent_env_id, agent_name
from eval.scenarios import SINE_FIT_START, EpisodeSpec, Scenario
from segway_env import SineReference, StepReference

__all__ = ["EpisodeResult", "ScenarioNotApplicable", "ScenarioRun", "make_env", "run_scenario"]


class ScenarioNotApplicable(ValueError):
    """The agent cannot run this scenario (its observation type is not supported); shown as "n/a"."""


@dataclass(frozen=True)
class EpisodeResult:
    """One scored episode: its spec, its trajectory and its metrics (:data:`eval.metrics.METRIC_NAMES`)."""

    spec: EpisodeSpec
    trajectory: Trajectory
    metrics: dict[str, float | bool]

    def row(self) -> dict[str, Any]:
        """A flat JSON-ready row: seed, condition, rider mass, training-range flag, then the metrics."""
        return {
            "seed": self.spec.seed,
            "condition": self.spec.condition,
            "rider_mass": self.spec.rider_mass,
            "in_training_range": self.spec.in_training_range,
            **self.metrics,
        }


@dataclass(frozen=True)
class ScenarioRun:
    """All episodes of one agent on one scenario."""

    agent: str
    env_id: str
    scenario: Scenario
    episodes: tuple[EpisodeResult, ...]

    @property
    def costs(self) -> np.ndarray[Any, np.dtype[np.float64]]:
        """Per-episode ``J``, in the scenario's episode order."""
        return np.asarray([float(e.metrics["J"]) for e in self.episodes], dtype=np.float64)


def make_env(env_id: str, scenario: Scenario, episode: EpisodeSpec) -> gym.Env[Any, Any]:
    """The env of one episode: the registered ``env_id`` with the scenario's configuration."""
    if env_id not in ENV_IDS:
        raise ValueError(f"env_id must be one of {list(ENV_IDS)}, got {env_id!r}")
    steps = round(scenario.duration / segway_env.DT)
    kwargs = scenario.env_config(ENV_IDS[env_id], episode)  # type: ignore[arg-type]
    # The rider mass comes from the episode's reset options; no random mass is drawn.
    # The scenario's physics backend picks the registered twin of the agent's id (SegwayRigid-v0, ...).
    return gym.make(
        scenario.env_id_for(env_id), max_episode_steps=steps, disable_env_checker=True, rider_mass_range=None, **kwargs
    )


def _reference_kind(ref: object) -> tuple[tuple[float, float] | None, tuple[float, float] | None]:
    step = (ref.amplitude, ref.time) if isinstance(ref, StepReference) else None
    sine = (ref.amplitude, ref.omega) if isinstance(ref, SineReference) else None
    return step, sine


def run_scenario(
    agent: Any,
    scenario: Scenario,
    *,
    episodes: Sequence[EpisodeSpec] | None = None,
    progress: Callable[[int], None] | None = None,
) -> ScenarioRun:
    """Run ``agent`` on every episode of ``scenario`` (or on ``episodes``), batched; return the scored run.

    Parameters
    ----------
    agent : Agent
        Anything with SB3's ``predict``; its ``env_id`` picks the env (see :func:`eval.registry.agent_env_id`).
    scenario : Scenario
        The task.
    episodes : sequence of EpisodeSpec, optional
        A subset of the scenario's episodes (default: all of them).
    progress : callable, optional
        Called with the number of env steps taken after each control period.

    Raises
    ------
    ScenarioNotApplicable
        The scenario does not support the agent's observation type.
    ValueError
        The agent returned actions of the wrong shape or non-finite actions.
    """
    env_id = agent_env_id(agent)
    observe = ENV_IDS[env_id]
    if not scenario.supports(observe):
        raise ScenarioNotApplicable(
            f"scenario {scenario.name!r} supports observations {scenario.observes}, agent {agent_name(agent)!r} "
            f"observes {observe!r} ({env_id})"
        )
    specs = tuple(scenario.episodes if episodes is None else episodes)
    n = len(specs)
    if n == 0:
        raise ValueError("run_scenario needs at least one episode")
    envs = [make_env(env_id, scenario, spec) for spec in specs]
    planned = round(scenario.duration / segway_env.DT)
    try:
        first = [env.reset(seed=spec.seed, options=spec.reset_options()) for env, spec in zip(envs, specs, strict=True)]
        obs = np.stack([o for o, _ in first]).astype(np.float32)
        rec: list[dict[str, list[Any]]] = [
            {"t": [i["time"]], "s": [i["state"]], "r": [i["reference"]], "f": [], "c": []} for _, i in first
        ]
        fell = [False] * n
        active = np.ones(n, dtype=bool)
        episode_start = np.ones(n, dtype=bool)
        state: Any = None
        while np.any(active):
            action, state = agent.predict(obs, state=state, episode_start=episode_start, deterministic=True)
            act = np.asarray(action, dtype=np.float32)
            if act.shape != (n, 1):
                act = act.reshape(n, -1) if act.size == n else act
            if act.shape != (n, 1):
                raise ValueError(
                    f"agent {agent_name(agent)!r} returned actions of shape {np.shape(action)} for {n} observations; "
                    f"predict must return ({n}, 1)"
                )
            episode_start = np.zeros(n, dtype=bool)
            stepped = 0
            for i in np.flatnonzero(active):
                o, _, terminated, truncated, info = envs[i].step(act[i])
                obs[i] = o
                r = rec[i]
                r["t"].append(info["time"])
                r["s"].append(info["state"])
                r["r"].append(info["reference"])
                r["f"].append(info["force"])
                r["c"].append(math.fsum(info["cost"].values()))
                stepped += 1
                if terminated or truncated:
                    active[i] = False
                    fell[i] = bool(terminated)
            if progress is not None:
                progress(stepped)
    finally:
        for env in envs:
            env.close()

    results = []
    fit_start = min(SINE_FIT_START, scenario.duration / 2)
    for spec, r, f in zip(specs, rec, fell, strict=True):
        traj = Trajectory(
            dt=segway_env.DT,
            planned_steps=planned,
            time=np.asarray(r["t"], dtype=np.float64),
            state=np.asarray(r["s"], dtype=np.float64),
            reference=np.asarray(r["r"], dtype=np.float64),
            force=np.asarray(r["f"], dtype=np.float64),
            cost_rate=np.asarray(r["c"], dtype=np.float64),
            fell=f,
        )
        step, sine = _reference_kind(spec.reference)
        metrics = episode_metrics(traj, step=step, sine=sine, sine_fit_start=fit_start)
        results.append(EpisodeResult(spec, traj, metrics))
    return ScenarioRun(agent_name(agent), env_id, scenario, tuple(results))
