"""A learned linear policy on the ``-v1`` error coordinates (trained by :mod:`train.ars`).

``a = clip(w · (f / scale), −1, 1)`` with ``f = v1_features(observation)``
(:func:`segway_env.formulation.v1_features`), or with ``history = k > 0`` the history feature of
the last ``k`` of them and the last ``k`` actions (:mod:`segway_env.history`, kept in ``state``),
or with ``filters = (τ₁, …)`` the features plus a filtered derivative of the first two of them
for each time constant τ (s), ``(c − z_τ)/τ`` with ``z_τ`` a first-order low-pass of ``c`` (the
"dirty derivative" of PID practice, i.e. ``s/(τs + 1)``; its states are kept in ``state``): on
``SegwayMeasured`` that is a velocity estimate of the tracking error and of the tilt from noisy
positions, a fixed linear filter whose output weights are learned. ``scale`` holds the feature
scales frozen at the end of training. The agent declares the ``-v0`` id,
so it runs every scenario and backend; a run directory holds ``linear_policy.json``
(``weights``, ``scale``, ``observe``, ``history``) and ``run.json``; a shipped multi-seed entry
(:func:`train.ars.ship.ship_ars`) adds the recipe's other seeds as run directories ``seeds/seed<k>/``,
loaded as :attr:`LinearPolicyAgent.seed_variants` (scored beside it by :mod:`eval.seeds`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from segway_env import DT, ENV_IDS
from segway_env.formulation import v1_features

__all__ = ["POLICY_FILE", "LinearPolicyAgent", "check_memory", "feature_dim", "position_entries"]

POLICY_FILE = "linear_policy.json"


def feature_dim(observe: Literal["state", "measured"], history: int = 0, filters: tuple[float, ...] = ()) -> int:
    """Size of the policy's input: 6 or 4 ``-v1`` features, ``history · (d + 1)`` with history, ``d + 2·len(filters)``."""
    if observe not in ("state", "measured"):
        raise ValueError(f"observe must be 'state' or 'measured', got {observe!r}")
    d = 6 if observe == "state" else 4
    return history * (d + 1) if history else d + 2 * len(filters)


def position_entries(
    observe: Literal["state", "measured"], history: int = 0, filters: tuple[float, ...] = ()
) -> NDArray[np.bool_]:
    """Which inputs are the absolute position ``x`` (or ``y_x``), the last ``-v1`` feature of each step.

    A weight there makes the steady state ``x ≠ r`` (the policy can trade tracking for staying near
    the track's centre); :mod:`train.ars` can hold those weights at zero.
    """
    d = feature_dim(observe)
    mask = np.zeros(feature_dim(observe, history, filters), dtype=bool)
    mask[[i * d + d - 1 for i in range(max(history, 1))]] = True
    return mask


def check_memory(history: int, filters: tuple[float, ...]) -> tuple[float, ...]:
    """Validate a policy's memory: ``history`` steps (int >= 0) or derivative-filter time constants; ``filters``."""
    if not (isinstance(history, int) and not isinstance(history, bool) and history >= 0):
        raise ValueError(f"history must be an integer >= 0 (steps of history), got {history!r}")
    taus = tuple(float(t) for t in filters)
    if any(not (math.isfinite(t) and t >= DT) for t in taus) or (taus and history):
        raise ValueError(
            f"filters must be time constants >= the control period {DT} s, not combined with history; "
            f"got filters={taus}, history={history}"
        )
    return taus


class LinearPolicyAgent:
    """``predict`` of a linear policy on the ``-v1`` features of ``-v0`` observations (stateless, batched)."""

    def __init__(
        self,
        weights: NDArray[np.float64],
        scale: NDArray[np.float64],
        observe: Literal["state", "measured"] = "state",
        name: str = "linear",
        history: int = 0,
        filters: tuple[float, ...] = (),
    ) -> None:
        w = np.asarray(weights, dtype=np.float64)
        sc = np.asarray(scale, dtype=np.float64)
        filters = check_memory(history, filters)
        dim = feature_dim(observe, history, filters)
        if w.shape[-1:] != (dim,) or sc.shape != (dim,):
            raise ValueError(
                f"weights and scale must each have {dim} entries for observe={observe!r}, history={history}, "
                f"filters={filters}, got {w.shape} and {sc.shape}"
            )
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(sc)) and np.all(sc > 0)):
            raise ValueError("weights must be finite and scale finite and > 0")
        self.weights, self.scale, self.observe, self.name, self.history = w, sc, observe, name, history
        self.filters = filters
        self.env_id = next(env_id for env_id, obs in ENV_IDS.items() if obs == observe)
        #: Training seed of this policy and the recipe's other seeds (set by the zoo; see :mod:`eval.seeds`).
        self.seed_label: str | None = None
        #: Env steps and CPU minutes of its training (:func:`agents.budget.training_budget` of ``run.json``).
        self.training_budget: dict[str, float] | None = None
        self.seed_variants: dict[str, LinearPolicyAgent] = {}

    def features(self, obs: NDArray[np.float32], state: Any, episode_start: NDArray[Any] | None) -> tuple[NDArray[np.float64], Any]:  # fmt: skip
        """The policy's input for a batch ``(n, d)`` of ``-v0`` observations, and the memory to keep."""
        from segway_env.history import history_advance, history_features

        f = v1_features(obs, self.observe)
        if self.filters:
            return self._filtered(f.astype(np.float64), state, episode_start)
        if not self.history:
            return f.astype(np.float64), None
        hist = history_advance(f, self.history, state, episode_start)
        return history_features(hist).astype(np.float64), hist

    def _filtered(self, f: NDArray[np.float64], state: Any, episode_start: NDArray[Any] | None) -> tuple[NDArray[np.float64], Any]:  # fmt: skip
        """``f`` and the dirty derivatives ``(c − z_τ)/τ`` of ``c = f[:, :2]``; the low-pass states after this step."""
        c = f[:, None, :2]  # (n, 1, 2)
        tau = np.asarray(self.filters)[None, :, None]  # (1, m, 1)
        fresh = np.repeat(c, len(self.filters), axis=1)
        z = fresh if state is None else np.asarray(state[0], dtype=np.float64)
        if state is not None and episode_start is not None:
            z = np.where(np.asarray(episode_start, dtype=bool)[:, None, None], fresh, z)
        derivative = (c - z) / tau
        return np.concatenate([f, derivative.reshape(len(f), -1)], axis=1), (z + (DT / tau) * (c - z),)

    def act(self, features: NDArray[np.float64]) -> NDArray[np.float32]:
        """``clip(w · features / scale)`` as ``(n, 1)``."""
        return np.clip((features / self.scale) @ self.weights, -1.0, 1.0).astype(np.float32)[:, None]

    def predict(
        self,
        observation: NDArray[Any] | dict[str, NDArray[Any]],
        state: Any = None,
        episode_start: NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """Normalised action ``(n, 1)`` for ``(n, d)`` observations (``(1,)`` for one)."""
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        f, memory = self.features(obs[None] if single else obs, state, episode_start)
        action = self.act(f)
        new_state = (memory[0], memory[1], action) if self.history else memory
        return (action[0] if single else action), new_state

    def to_dict(self) -> dict[str, Any]:
        """What ``linear_policy.json`` holds."""
        return {
            "weights": self.weights.tolist(),
            "scale": self.scale.tolist(),
            "observe": self.observe,
            "history": self.history,
            "filters": list(self.filters),
        }

    @classmethod
    def load(cls, directory: str | Path, name: str | None = None) -> LinearPolicyAgent:
        """The agent of ``directory/linear_policy.json``, with its seed (``run.json``) and ``seeds/*`` variants."""
        path = Path(directory) / POLICY_FILE
        if not path.is_file():
            raise ValueError(f"{path} is missing: a linear-policy run directory needs {POLICY_FILE}")
        try:
            data = json.loads(path.read_text())
            agent = cls(
                np.asarray(data["weights"]),
                np.asarray(data["scale"]),
                data["observe"],
                name or path.parent.name,
                int(data.get("history", 0)),
                tuple(data.get("filters", ())),
            )
            run = path.parent / "run.json"
            if run.is_file():
                from agents.budget import training_budget

                recorded = json.loads(run.read_text())
                agent.seed_label = f"seed {recorded['seed']}"
                agent.training_budget = training_budget(recorded)
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ValueError(f"{path} is not a linear policy ({type(exc).__name__}: {exc})") from exc
        seeds = path.parent / "seeds"
        for sub in sorted(seeds.iterdir() if seeds.is_dir() else []):
            variant = cls.load(sub, name=f"{agent.name} ({sub.name})")
            agent.seed_variants[variant.seed_label or sub.name] = variant
        return agent
