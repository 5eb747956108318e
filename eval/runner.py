"""Run an agent on a scenario: every episode in lockstep, one batched ``predict`` per control period.

Episodes that share an env configuration run as rows of the registered native vector env
(``gym.make_vec(id, vectorization_mode="vector_entry_point")``, bit-identical to the single env),
others (backends without one) as one :class:`segway_env.SegwayEnv` each built with ``gym.make``;
either way the registered id, its version and its time limit are what is scored, every episode is
reset with its own seed and options, and all are stepped together: the agent sees the stacked observations ``(n_episodes, obs_dim)``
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
from numpy.typing import NDArray

import segway_env
from eval.metrics import Trajectory, episode_metrics
from eval.registry import ENV_IDS, agent_env_id, agent_name
from eval.scenarios import SINE_FIT_START, EpisodeSpec, Scenario
from segway_env import SineReference, StepReference

FloatArray = NDArray[np.float64]
ObsArray = NDArray[np.float32]
BoolArray = NDArray[np.bool_]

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


#: What one control period of one episode records: time s, state, reference m, force N, cost rate 1/s.
_Record = tuple[float, FloatArray, float, float, float]
_COST_KEYS = ("position", "velocity", "tilt", "tilt_rate", "effort")


class _SingleEnvs:
    """Episodes stepped one :class:`segway_env.SegwayEnv` each (any backend)."""

    def __init__(self, env_id: str, scenario: Scenario, specs: Sequence[EpisodeSpec]) -> None:
        self.specs = list(specs)
        self.envs = [make_env(env_id, scenario, spec) for spec in self.specs]

    def reset(self) -> tuple[ObsArray, list[tuple[float, FloatArray, float]]]:
        out = [env.reset(seed=s.seed, options=s.reset_options()) for env, s in zip(self.envs, self.specs, strict=True)]
        return np.stack([o for o, _ in out]), [(i["time"], i["state"], i["reference"]) for _, i in out]

    def step(self, actions: ObsArray, active: BoolArray) -> list[tuple[int, ObsArray, bool, bool, _Record]]:
        done = []
        for j in np.flatnonzero(active):
            o, _, terminated, truncated, info = self.envs[j].step(actions[j])
            rec = (info["time"], info["state"], info["reference"], info["force"], math.fsum(info["cost"].values()))
            done.append((int(j), o, bool(terminated), bool(truncated), rec))
        return done

    def close(self) -> None:
        for env in self.envs:
            env.close()


class _VectorEnv:
    """Episodes of one env configuration stepped as rows of the native :class:`segway_env.vector.SegwayVectorEnv`.

    Row ``i`` is reset with its own seed and options (``reset_rows``) and reproduces the single env
    bit for bit (``tests/segway_env/test_vector.py``; ``tests/eval`` checks the metrics agree).
    Rows that finished are stepped with a zero action and ignored (the env autoresets them).
    """

    def __init__(self, env_id: str, scenario: Scenario, specs: Sequence[EpisodeSpec]) -> None:
        self.specs = list(specs)
        steps = round(scenario.duration / segway_env.DT)
        kwargs = scenario.env_config(ENV_IDS[env_id], self.specs[0])  # type: ignore[arg-type]
        self.env: Any = gym.make_vec(
            scenario.env_id_for(env_id),
            num_envs=len(self.specs),
            vectorization_mode="vector_entry_point",
            max_episode_steps=steps,
            rider_mass_range=None,
            **kwargs,
        )

    def reset(self) -> tuple[ObsArray, list[tuple[float, FloatArray, float]]]:
        rows = np.arange(len(self.specs))
        obs, info = self.env.unwrapped.reset_rows(
            rows, [s.seed for s in self.specs], [s.reset_options() for s in self.specs]
        )
        return obs, [(float(info["time"][j]), info["state"][j].copy(), float(info["reference"][j])) for j in rows]

    def step(self, actions: ObsArray, active: BoolArray) -> list[tuple[int, ObsArray, bool, bool, _Record]]:
        act = np.where(active[:, None], actions, np.float32(0.0)).astype(np.float32)
        obs, _, terminated, truncated, info = self.env.step(act)
        cost = info["cost"]
        done = []
        for j in np.flatnonzero(active):
            rec = (
                float(info["time"][j]),
                info["state"][j].copy(),
                float(info["reference"][j]),
                float(info["force"][j]),
                math.fsum(float(cost[k][j]) for k in _COST_KEYS),
            )
            done.append((int(j), obs[j], bool(terminated[j]), bool(truncated[j]), rec))
        return done

    def close(self) -> None:
        self.env.close()


def _groups(
    env_id: str, scenario: Scenario, specs: Sequence[EpisodeSpec], vectorize: bool
) -> list[tuple[list[int], _SingleEnvs | _VectorEnv]]:
    """Episodes grouped by env configuration; a group runs on the vector env where the backend has one."""
    observe = ENV_IDS[env_id]
    run_id = scenario.env_id_for(env_id)
    vector = vectorize and gym.spec(run_id).vector_entry_point is not None
    if not vector:
        return [(list(range(len(specs))), _SingleEnvs(env_id, scenario, specs))]
    keyed: dict[str, list[int]] = {}
    for i, spec in enumerate(specs):
        key = repr(sorted(scenario.env_config(observe, spec).items()))  # type: ignore[arg-type]
        keyed.setdefault(key, []).append(i)
    return [(idx, _VectorEnv(env_id, scenario, [specs[i] for i in idx])) for idx in keyed.values()]


def run_scenario(
    agent: Any,
    scenario: Scenario,
    *,
    episodes: Sequence[EpisodeSpec] | None = None,
    progress: Callable[[int], None] | None = None,
    vectorize: bool = True,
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
    vectorize : bool
        Step episodes that share an env configuration as rows of the native vector env (where the
        backend registers one); ``False`` uses one single env per episode. Results are identical.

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
    planned = round(scenario.duration / segway_env.DT)
    groups = _groups(env_id, scenario, specs, vectorize)
    try:
        obs: ObsArray | None = None
        rec: list[dict[str, list[Any]]] = [{} for _ in range(n)]
        for idx, group in groups:
            o, firsts = group.reset()
            if obs is None:
                obs = np.zeros((n, o.shape[1]), dtype=np.float32)
            obs[idx] = o
            for i, (t0, s0, r0) in zip(idx, firsts, strict=True):
                rec[i] = {"t": [t0], "s": [s0], "r": [r0], "f": [], "c": []}
        if obs is None:  # pragma: no cover - n >= 1 gives at least one group
            raise RuntimeError("no episode was reset")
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
            if not np.all(np.isfinite(act[active])):
                raise ValueError(f"agent {agent_name(agent)!r} returned non-finite actions {act[active].ravel()}")
            episode_start = np.zeros(n, dtype=bool)
            stepped = 0
            for idx, group in groups:
                ix = np.asarray(idx)
                for j, o, terminated, truncated, (t_k, s_k, r_k, f_k, c_k) in group.step(act[ix], active[ix]):
                    i = idx[j]
                    obs[i] = o
                    rr = rec[i]
                    rr["t"].append(t_k)
                    rr["s"].append(s_k)
                    rr["r"].append(r_k)
                    rr["f"].append(f_k)
                    rr["c"].append(c_k)
                    stepped += 1
                    if terminated or truncated:
                        active[i] = False
                        fell[i] = terminated
            if progress is not None:
                progress(stepped)
    finally:
        for _, group in groups:
            group.close()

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
