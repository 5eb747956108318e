"""Run one agent for one episode and read a step response off it (used by the tests and ``segway-paper``).

This is a convenience for the classical agents' own checks; the benchmark's scoring lives in ``eval``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from baselines._common import FloatArray, check_positive
from baselines.protocol import Agent

__all__ = ["Episode", "rollout", "step_metrics"]


@dataclass(frozen=True)
class Episode:
    """One episode, sampled once per control period.

    Attributes
    ----------
    time : ndarray (T + 1,)
        Times of the observations, s (``time[0] = 0``).
    states : ndarray (T + 1, 4)
        True states ``[x, ẋ, θ, θ̇]`` from ``info["state"]``.
    observations : ndarray (T + 1, obs_dim)
        What the agent saw.
    references : ndarray (T + 1,)
        ``r`` at each observation, m.
    actions : ndarray (T,)
        Normalised actions the agent returned.
    forces : ndarray (T,)
        Forces the env applied, N.
    rewards : ndarray (T,)
        Rewards.
    rider_mass : float
        Rider mass of the episode, kg.
    fell : bool
        Whether the episode ended by termination (a fall or a track exit).
    memories : list
        The agent's ``state`` after each step (``None`` entries for memoryless agents).
    """

    time: FloatArray
    states: FloatArray
    observations: FloatArray
    references: FloatArray
    actions: FloatArray
    forces: FloatArray
    rewards: FloatArray
    rider_mass: float
    fell: bool
    memories: list[Any]


def rollout(
    agent: Agent,
    env: gym.Env[Any, Any],
    *,
    seed: int | None = 0,
    options: dict[str, Any] | None = None,
    steps: int = 1000,
) -> Episode:
    """Run ``agent`` on ``env`` for at most ``steps`` periods (until termination or truncation).

    ``options`` go to ``env.reset``; the agent is called with one observation at a time and its
    memory is carried across calls.
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    obs, info = env.reset(seed=seed, options=options)
    times, states, observations, refs = [info["time"]], [info["state"]], [obs], [info["reference"]]
    actions, forces, rewards, memories = [], [], [], []
    memory = None
    fell = False
    for _ in range(steps):
        action, memory = agent.predict(obs, memory)
        obs, reward, terminated, truncated, info = env.step(action)
        actions.append(float(np.asarray(action).reshape(-1)[0]))
        forces.append(info["force"])
        rewards.append(float(reward))
        memories.append(memory)
        times.append(info["time"])
        states.append(info["state"])
        observations.append(obs)
        refs.append(info["reference"])
        if terminated:
            fell = True
            break
        if truncated:
            break
    return Episode(
        time=np.asarray(times, dtype=np.float64),
        states=np.asarray(states, dtype=np.float64),
        observations=np.asarray(observations, dtype=np.float64),
        references=np.asarray(refs, dtype=np.float64),
        actions=np.asarray(actions),
        forces=np.asarray(forces),
        rewards=np.asarray(rewards),
        rider_mass=float(info["rider_mass"]),
        fell=fell,
        memories=memories,
    )


def step_metrics(episode: Episode, *, band: float = 0.02, window: float = 1.0) -> dict[str, float]:
    """Step-response figures of the cart position against a constant final reference.

    Parameters
    ----------
    episode : Episode
        A step-reference episode (the reference constant after its jump).
    band : float
        Settling band, relative to the step size (2 % by default).
    window : float
        Length of the final window over which the steady-state error is averaged, s.

    Returns
    -------
    dict
        ``settling_time`` (s; the time after which ``|x − r|`` stays inside ``band · |r_final|``,
        ``inf`` if it never does or the episode fell), ``steady_state_error`` (m, mean ``|x − r|``
        over the final ``window``), ``overshoot`` (fraction of the step beyond ``r_final``),
        ``max_tilt`` (rad).
    """
    check_positive("band", band, "(relative)")
    check_positive("window", window, "s")
    r_final = float(episode.references[-1])
    if r_final == 0.0:
        raise ValueError("step_metrics needs a non-zero final reference; use reference='step'")
    err = episode.states[:, 0] - episode.references
    outside = np.abs(err) > band * abs(r_final)
    if episode.fell or outside[-1]:
        settling = float("inf")
    else:
        idx = np.nonzero(outside)[0]
        settling = float(episode.time[idx[-1] + 1]) if idx.size else 0.0
    n_win = max(1, round(window / max(float(np.diff(episode.time).mean()), 1e-12)))
    return {
        "settling_time": settling,
        "steady_state_error": float(np.mean(np.abs(err[-n_win:]))),
        "overshoot": float(max(0.0, (episode.states[:, 0].max() - r_final) / r_final) if r_final > 0 else 0.0),
        "max_tilt": float(np.abs(episode.states[:, 2]).max()),
    }
