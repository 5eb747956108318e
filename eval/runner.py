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

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

import segway_env
from baselines import OBS_NAMES
from baselines.protocol import Agent
from eval.envgroups import EnvGroup, SingleEnvs, VectorEnvRows, group_key, make_env
from eval.metrics import Trajectory, episode_metrics
from eval.registry import ENV_IDS, agent_env_id, agent_name
from eval.scenarios import SINE_FIT_START, EpisodeSpec, Scenario
from segway_env import SineReference, StepReference

FloatArray = NDArray[np.float64]
ObsArray = NDArray[np.float32]
BoolArray = NDArray[np.bool_]

__all__ = ["EpisodeResult", "NotRun", "ScenarioNotApplicable", "ScenarioRun", "make_env", "run_batch", "run_scenario"]


class ScenarioNotApplicable(ValueError):
    """The agent cannot run this scenario (its observation type is not supported); shown as "n/a"."""


@dataclass(frozen=True)
class NotRun:
    """Why an agent has no run of a scenario; the board shows it as ``n/a`` with ``str(self)`` as the reason.

    ``applicable=False``: the scenario does not support the agent's observation type, a skip and
    not a failure; otherwise ``reason`` is the error its run stopped on.
    """

    reason: str
    applicable: bool = True

    def __str__(self) -> str:
        return f"n/a: {self.reason}"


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

    @property
    def condition_costs(self) -> dict[str, FloatArray]:
        """Per-episode ``J`` of each condition, conditions and episodes in the scenario's order."""
        j = self.costs
        conds = [e.spec.condition for e in self.episodes]
        return {c: j[[i for i, x in enumerate(conds) if x == c]] for c in dict.fromkeys(conds)}


def _reference_kind(ref: object) -> tuple[tuple[float, float] | None, tuple[float, float] | None]:
    step = (ref.amplitude, ref.time) if isinstance(ref, StepReference) else None
    sine = (ref.amplitude, ref.omega) if isinstance(ref, SineReference) else None
    return step, sine


class _Job:
    """One (agent, scenario) pair of a batch: its episodes, and their recordings once the batch ends."""

    def __init__(self, agent: int, scenario: Scenario, specs: Sequence[EpisodeSpec]) -> None:
        self.agent = agent
        self.scenario = scenario
        self.specs = tuple(specs)
        self.planned = round(scenario.duration / segway_env.DT)
        self.episodes: list[EpisodeResult | None] = [None] * len(self.specs)


class _Group:
    """One env holding rows of several jobs, with its own recordings ``(periods + 1, rows, ...)``.

    Rows are in job order, so each agent's rows are one contiguous slice of the group; ``pos`` maps
    them to the agent's rows (its observation batch).
    """

    def __init__(self, env: EnvGroup, rows: list[tuple[int, int]], jobs: list[_Job], position: dict[Any, int]) -> None:
        self.env = env
        self.rows = rows
        self.planned = jobs[rows[0][0]].planned
        m, p = len(rows), self.planned
        self.times, self.refs = np.zeros((p + 1, m)), np.zeros((p + 1, m))
        self.states = np.zeros((p + 1, m, 4))
        self.forces, self.costs = np.zeros((p, m)), np.zeros((p, m))
        self.length = np.full(m, p)
        self.fell = np.zeros(m, dtype=bool)
        self.on = np.ones(m, dtype=bool)
        agent_of = [jobs[jn].agent for jn, _ in rows]
        self.slices: list[tuple[int, slice, NDArray[np.intp]]] = []
        for i in dict.fromkeys(agent_of):
            lo = agent_of.index(i)
            hi = len(agent_of) - agent_of[::-1].index(i)
            self.slices.append((i, slice(lo, hi), np.asarray([position[r] for r in rows[lo:hi]])))

    def reset(self, obs: list[ObsArray]) -> None:
        rec = self.env.reset()
        o, self.times[0], self.states[0], self.refs[0] = rec.obs, rec.time, rec.state, rec.reference
        for i, sl, pos in self.slices:
            obs[i][pos] = o[sl]

    def step(self, k: int, acts: list[ObsArray], active: list[BoolArray], obs: list[ObsArray]) -> int:
        """Step the rows still running at period ``k``; update ``active`` and ``obs``; return the rows stepped."""
        if k >= self.planned:
            return 0
        act = np.zeros((len(self.rows), 1), np.float32)
        for i, sl, pos in self.slices:
            self.on[sl] = active[i][pos]
            act[sl] = acts[i][pos]
        on = self.on
        if not on.any():
            return 0
        rec = self.env.step(act, on)
        o, self.times[k + 1], self.states[k + 1], self.refs[k + 1] = rec.obs, rec.time, rec.state, rec.reference
        self.forces[k], self.costs[k] = rec.force, rec.cost
        ended = on & (rec.terminated | rec.truncated | (k + 1 >= self.planned))
        self.fell |= on & rec.terminated
        self.length[ended] = k + 1
        for i, sl, pos in self.slices:
            obs[i][pos] = o[sl]
            active[i][pos[ended[sl]]] = False
        return int(np.count_nonzero(on))

    def collect(self, jobs: list[_Job]) -> None:
        """Hand every row's trajectory and metrics to its job."""
        for g, (jn, e) in enumerate(self.rows):
            job = jobs[jn]
            spec, steps = job.specs[e], int(self.length[g])
            traj = Trajectory(
                dt=segway_env.DT,
                planned_steps=self.planned,
                time=self.times[: steps + 1, g].copy(),
                state=self.states[: steps + 1, g].copy(),
                reference=self.refs[: steps + 1, g].copy(),
                force=self.forces[:steps, g].copy(),
                cost_rate=self.costs[:steps, g].copy(),
                fell=bool(self.fell[g]),
            )
            step, sine = _reference_kind(spec.reference)
            fit_start = min(SINE_FIT_START, job.scenario.duration / 2)
            metrics = episode_metrics(traj, step=step, sine=sine, sine_fit_start=fit_start)
            job.episodes[e] = EpisodeResult(spec, traj, metrics)


def _actions(agent: Any, obs: ObsArray, state: Any, start: BoolArray, active: BoolArray) -> tuple[ObsArray, Any]:
    n = obs.shape[0]
    action, state = agent.predict(obs, state=state, episode_start=start, deterministic=True)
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
    return act, state


def _jobs(
    agents: Sequence[Agent],
    env_ids: list[str],
    scenarios: Sequence[Scenario],
    episodes: Sequence[EpisodeSpec] | None,
    results: list[dict[str, ScenarioRun | NotRun]],
    raise_errors: bool,
    pairs: Callable[[int, Scenario], bool] | None = None,
) -> list[_Job]:
    jobs = []
    for i, (agent, env_id) in enumerate(zip(agents, env_ids, strict=True)):
        observe = ENV_IDS[env_id]
        for scen in scenarios:
            if pairs is not None and not pairs(i, scen):
                continue
            if not scen.supports(observe):
                exc = ScenarioNotApplicable(
                    f"scenario {scen.name!r} supports observations {scen.observes}, agent {agent_name(agent)!r} "
                    f"observes {observe!r} ({env_id})"
                )
                if raise_errors:
                    raise exc
                results[i][scen.name] = NotRun(str(exc), applicable=False)
                continue
            specs = tuple(scen.episodes if episodes is None else episodes)
            if not specs:
                raise ValueError("run_scenario needs at least one episode")
            jobs.append(_Job(i, scen, specs))
    return jobs


def run_batch(
    agents: Sequence[Agent],
    scenarios: Sequence[Scenario],
    *,
    progress: Callable[[int], None] | None = None,
    vectorize: bool = True,
    raise_errors: bool = False,
    episodes: Sequence[EpisodeSpec] | None = None,
    pairs: Callable[[int, Scenario], bool] | None = None,
) -> list[dict[str, ScenarioRun | NotRun]]:
    """Run every agent on every scenario at once; ``result[i][name]`` is agent ``i``'s run or why it has none (:class:`NotRun`).

    All episodes of all (agent, scenario) pairs step in lockstep, period by period. Episodes that
    share the id that runs, the env configuration and the episode length are rows of one native
    vector env, *whatever the agent or scenario* (the env's cost per step hardly grows with its
    rows); the others run one single env each. Each agent gets one batched ``predict`` per period
    on all its rows (every scenario it runs, in a fixed order), so stateless and stateful agents
    alike are batched: its ``state`` is carried between calls and ``episode_start`` is true on
    period 0 only. A finished row keeps its last observation and its actions are ignored (zero on
    the vector env).

    A scenario that does not support an agent's observation type is n/a
    (:class:`ScenarioNotApplicable`'s message). An agent whose ``predict`` raises, or returns actions
    of the wrong shape or non-finite ones, is stopped and then run scenario by scenario, so only the
    scenarios it fails on read "n/a: <error>"; ``raise_errors=True`` raises instead. ``episodes`` restricts every scenario to those episodes;
    ``pairs(i, scenario)``, when given, says whether agent ``i`` runs ``scenario`` at all (a pair it
    refuses has no entry in the result).
    """
    results: list[dict[str, ScenarioRun | NotRun]] = [{} for _ in agents]
    env_ids = [agent_env_id(a) for a in agents]
    jobs = _jobs(agents, env_ids, scenarios, episodes, results, raise_errors, pairs)
    keyed: dict[Any, list[tuple[int, int]]] = {}
    for jn, job in enumerate(jobs):
        for e, spec in enumerate(job.specs):
            key = group_key(env_ids[job.agent], job.scenario, spec, vectorize)
            keyed.setdefault(("single", jn) if key is None else key, []).append((jn, e))
    agent_rows = [
        [(jn, e) for jn, job in enumerate(jobs) if job.agent == i for e in range(len(job.specs))]
        for i in range(len(agents))
    ]
    position = {row: p for rows in agent_rows for p, row in enumerate(rows)}
    groups: list[_Group] = []
    try:
        for key, rows in keyed.items():
            first = jobs[rows[0][0]]
            specs = [jobs[jn].specs[e] for jn, e in rows]
            env_id = env_ids[first.agent]
            env: EnvGroup = (
                SingleEnvs(env_id, first.scenario, specs)
                if key[0] == "single"
                else VectorEnvRows(env_id, first.scenario, specs)
            )
            groups.append(_Group(env, rows, jobs, position))
        obs = [np.zeros((len(r), len(OBS_NAMES[ENV_IDS[env_ids[i]]])), np.float32) for i, r in enumerate(agent_rows)]
        active = [np.ones(len(r), dtype=bool) for r in agent_rows]
        for group in groups:
            group.reset(obs)
        states: list[Any] = [None] * len(agents)
        failed: dict[int, NotRun] = {}
        acts = [np.zeros((len(r), 1), np.float32) for r in agent_rows]
        k = 0
        while any(a.any() for a in active):
            for i, agent in enumerate(agents):
                if not active[i].any():
                    continue
                try:
                    acts[i], states[i] = _actions(agent, obs[i], states[i], np.full(len(obs[i]), k == 0), active[i])
                except Exception as exc:
                    if raise_errors:
                        raise
                    failed[i] = NotRun(f"{type(exc).__name__}: {exc}")
                    active[i][:] = False
            stepped = sum(group.step(k, acts, active, obs) for group in groups)
            k += 1
            if progress is not None:
                progress(stepped)
    finally:
        for group in groups:
            group.env.close()
    for group in groups:
        group.collect(jobs)
    for i, msg in failed.items():
        mine = [job.scenario for job in jobs if job.agent == i]
        for scen in mine:
            # Which scenario broke the agent? Run each alone (one scenario only: the message stands).
            alone = run_batch([agents[i]], [scen], vectorize=vectorize, episodes=episodes) if len(mine) > 1 else None
            results[i][scen.name] = alone[0][scen.name] if alone is not None else msg
    for job in jobs:
        name = job.scenario.name
        if name not in results[job.agent]:
            episodes_done = tuple(e for e in job.episodes if e is not None)
            results[job.agent][name] = ScenarioRun(
                agent_name(agents[job.agent]), env_ids[job.agent], job.scenario, episodes_done
            )
    return results


def run_scenario(
    agent: Agent,
    scenario: Scenario,
    *,
    episodes: Sequence[EpisodeSpec] | None = None,
    progress: Callable[[int], None] | None = None,
    vectorize: bool = True,
) -> ScenarioRun:
    """Run ``agent`` on every episode of ``scenario`` (or on ``episodes``), batched; return the scored run.

    :func:`run_batch` for one agent and one scenario, errors raised.

    Raises
    ------
    ScenarioNotApplicable
        The scenario does not support the agent's observation type.
    ValueError
        The agent returned actions of the wrong shape or non-finite actions.
    """
    (runs,) = run_batch(
        [agent], [scenario], progress=progress, vectorize=vectorize, raise_errors=True, episodes=episodes
    )
    run = runs[scenario.name]
    if not isinstance(run, ScenarioRun):  # pragma: no cover - raise_errors=True raises instead
        raise RuntimeError(str(run))
    return run
