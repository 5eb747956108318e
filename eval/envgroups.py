"""The envs a batch of episodes runs on: rows of the native vector env, or one single env each.

Both give, per control period, one entry per row (observation, terminated, truncated, time, true
state, reference, applied force, cost rate) so the runner (:mod:`eval.runner`) records every row
with a handful of array assignments.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import segway_env
from eval.registry import ENV_IDS
from eval.scenarios import EpisodeSpec, Scenario
from segway_env.cost import COST_TERMS

FloatArray = NDArray[np.float64]
ObsArray = NDArray[np.float32]
BoolArray = NDArray[np.bool_]

__all__ = [
    "EnvGroup",
    "ResetRecord",
    "SingleEnvs",
    "StepRecord",
    "VectorEnvRows",
    "cost_rate",
    "group_key",
    "make_env",
]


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


def group_key(env_id: str, scenario: Scenario, spec: EpisodeSpec, vectorize: bool) -> tuple[str, str, int] | None:
    """Episodes with equal keys can share one vector env; ``None`` when the episode needs a single env.

    The key is the id that runs, the env configuration and the planned number of periods.
    """
    run_id = scenario.env_id_for(env_id)
    if not vectorize or gym.spec(run_id).vector_entry_point is None:
        return None
    config = repr(sorted(scenario.env_config(ENV_IDS[env_id], spec).items()))  # type: ignore[arg-type]
    return run_id, config, round(scenario.duration / segway_env.DT)


class StepRecord(NamedTuple):
    """What one control period of a group records, one entry per row (rows that were inactive hold anything)."""

    obs: ObsArray
    terminated: BoolArray
    truncated: BoolArray
    time: FloatArray  #: s
    state: FloatArray  #: ``(rows, 4)``
    reference: FloatArray  #: m
    force: FloatArray  #: applied, N
    cost: FloatArray  #: the cost rate, 1/s: the terms of ``info["cost"]`` summed in the order of COST_TERMS


class ResetRecord(NamedTuple):
    """What a group's reset records, one entry per row."""

    obs: ObsArray
    time: FloatArray
    state: FloatArray
    reference: FloatArray


def cost_rate(cost: Mapping[str, Any]) -> Any:
    """The sum of an ``info["cost"]`` mapping's terms (floats or arrays), in the order of :data:`COST_TERMS`."""
    total = cost[COST_TERMS[0]]
    for term in COST_TERMS[1:]:
        total = total + cost[term]
    return total


class SingleEnvs:
    """Episodes stepped one :class:`segway_env.SegwayEnv` each (any backend)."""

    def __init__(self, env_id: str, scenario: Scenario, specs: Sequence[EpisodeSpec]) -> None:
        self.specs = list(specs)
        self.envs = [make_env(env_id, scenario, spec) for spec in self.specs]
        self.size = len(self.specs)

    def reset(self) -> ResetRecord:
        out = [env.reset(seed=s.seed, options=s.reset_options()) for env, s in zip(self.envs, self.specs, strict=True)]
        return ResetRecord(
            np.stack([o for o, _ in out]),
            np.asarray([i["time"] for _, i in out], dtype=np.float64),
            np.stack([i["state"] for _, i in out]).astype(np.float64),
            np.asarray([i["reference"] for _, i in out], dtype=np.float64),
        )

    def step(self, actions: ObsArray, active: BoolArray) -> StepRecord:
        m = len(self.envs)
        obs: ObsArray | None = None
        term, trunc = np.zeros(m, dtype=bool), np.zeros(m, dtype=bool)
        t, ref, force, cost = np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m)
        state = np.zeros((m, 4))
        for j in np.flatnonzero(active):
            o, _, terminated, truncated, info = self.envs[j].step(actions[j])
            if obs is None:
                obs = np.zeros((m, np.shape(o)[0]), dtype=np.float32)
            obs[j] = o
            term[j], trunc[j] = bool(terminated), bool(truncated)
            t[j], state[j], ref[j], force[j] = info["time"], info["state"], info["reference"], info["force"]
            cost[j] = cost_rate(info["cost"])
        return StepRecord(
            (np.zeros((m, 0), np.float32) if obs is None else obs), term, trunc, t, state, ref, force, cost
        )

    def close(self) -> None:
        for env in self.envs:
            env.close()


class VectorEnvRows:
    """Episodes of one env configuration stepped as rows of the native :class:`segway_env.vector.SegwayVectorEnv`.

    Row ``i`` is reset with its own seed and options (``reset_rows``) and reproduces the single env
    bit for bit (``tests/segway_env/test_vector.py``; ``tests/eval`` checks the metrics agree).
    Rows that finished are stepped with a zero action and ignored (the env autoresets them).
    """

    def __init__(self, env_id: str, scenario: Scenario, specs: Sequence[EpisodeSpec]) -> None:
        self.specs = list(specs)
        self.size = len(self.specs)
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

    def reset(self) -> ResetRecord:
        rows = np.arange(len(self.specs))
        obs, info = self.env.unwrapped.reset_rows(
            rows, [s.seed for s in self.specs], [s.reset_options() for s in self.specs]
        )
        return ResetRecord(
            np.asarray(obs),
            np.asarray(info["time"], dtype=np.float64),
            np.array(info["state"], dtype=np.float64),
            np.asarray(info["reference"], dtype=np.float64),
        )

    def step(self, actions: ObsArray, active: BoolArray) -> StepRecord:
        act = np.where(active[:, None], actions, np.float32(0.0)).astype(np.float32)
        obs, _, terminated, truncated, info = self.env.step(act)
        cost = cost_rate(info["cost"])
        return StepRecord(
            np.asarray(obs),
            np.asarray(terminated, dtype=bool),
            np.asarray(truncated, dtype=bool),
            np.asarray(info["time"], dtype=np.float64),
            np.array(info["state"], dtype=np.float64),
            np.asarray(info["reference"], dtype=np.float64),
            np.asarray(info["force"], dtype=np.float64),
            np.asarray(cost, dtype=np.float64),
        )

    def close(self) -> None:
        self.env.close()


EnvGroup = SingleEnvs | VectorEnvRows
