"""A learned linear policy on the ``-v1`` error coordinates (trained by :mod:`train.ars`).

``a = clip(w · (f / scale), −1, 1)`` with ``f = v1_features(observation)``
(:func:`segway_env.formulation.v1_features`), or with ``history = k > 0`` the history feature of
the last ``k`` of them and the last ``k`` actions (:mod:`segway_env.history`, kept in ``state``),
and ``scale`` the feature scales frozen at the end of training. The agent declares the ``-v0`` id,
so it runs every scenario and backend; a run directory holds ``linear_policy.json``
(``weights``, ``scale``, ``observe``, ``history``) and ``run.json``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from segway_env.formulation import v1_features

__all__ = ["POLICY_FILE", "LinearPolicyAgent", "feature_dim"]

POLICY_FILE = "linear_policy.json"


def feature_dim(observe: Literal["state", "measured"], history: int = 0) -> int:
    """Size of the policy's input: 6 or 4 ``-v1`` features, or ``history · (d + 1)`` with history."""
    if observe not in ("state", "measured"):
        raise ValueError(f"observe must be 'state' or 'measured', got {observe!r}")
    d = 6 if observe == "state" else 4
    return history * (d + 1) if history else d


class LinearPolicyAgent:
    """``predict`` of a linear policy on the ``-v1`` features of ``-v0`` observations (stateless, batched)."""

    def __init__(
        self,
        weights: NDArray[np.float64],
        scale: NDArray[np.float64],
        observe: Literal["state", "measured"] = "state",
        name: str = "linear",
        history: int = 0,
    ) -> None:
        w = np.asarray(weights, dtype=np.float64)
        sc = np.asarray(scale, dtype=np.float64)
        if not (isinstance(history, int) and history >= 0):
            raise ValueError(f"history must be an integer >= 0 (steps of history), got {history!r}")
        dim = feature_dim(observe, history)
        if w.shape[-1:] != (dim,) or sc.shape != (dim,):
            raise ValueError(
                f"weights and scale must each have {dim} entries for observe={observe!r}, history={history}, "
                f"got {w.shape} and {sc.shape}"
            )
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(sc)) and np.all(sc > 0)):
            raise ValueError("weights must be finite and scale finite and > 0")
        self.weights, self.scale, self.observe, self.name, self.history = w, sc, observe, name, history
        self.env_id = "Segway-v0" if observe == "state" else "SegwayMeasured-v0"

    def features(self, obs: NDArray[np.float32], state: Any, episode_start: NDArray[Any] | None) -> tuple[NDArray[np.float64], Any]:  # fmt: skip
        """The policy's input for a batch ``(n, d)`` of ``-v0`` observations, and the history to keep."""
        from segway_env.history import history_advance, history_features

        f = v1_features(obs, self.observe)
        if not self.history:
            return f.astype(np.float64), None
        hist = history_advance(f, self.history, state, episode_start)
        return history_features(hist).astype(np.float64), hist

    def act(self, features: NDArray[np.float64]) -> NDArray[np.float32]:
        """``clip(w · features / scale)`` as ``(n, 1)``."""
        return np.clip((features / self.scale) @ self.weights, -1.0, 1.0).astype(np.float32)[:, None]

    def predict(
        self,
        observation: NDArray[Any],
        state: Any = None,
        episode_start: NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """Normalised action ``(n, 1)`` for ``(n, d)`` observations (``(1,)`` for one)."""
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        f, hist = self.features(obs[None] if single else obs, state, episode_start)
        action = self.act(f)
        new_state = None if hist is None else (hist[0], hist[1], action)
        return (action[0] if single else action), new_state

    def to_dict(self) -> dict[str, Any]:
        """What ``linear_policy.json`` holds."""
        return {
            "weights": self.weights.tolist(),
            "scale": self.scale.tolist(),
            "observe": self.observe,
            "history": self.history,
        }

    @classmethod
    def load(cls, directory: str | Path, name: str | None = None) -> LinearPolicyAgent:
        """The agent of ``directory/linear_policy.json``."""
        path = Path(directory) / POLICY_FILE
        if not path.is_file():
            raise ValueError(f"{path} is missing: a linear-policy run directory needs {POLICY_FILE}")
        try:
            data = json.loads(path.read_text())
            return cls(
                np.asarray(data["weights"]),
                np.asarray(data["scale"]),
                data["observe"],
                name or path.parent.name,
                int(data.get("history", 0)),
            )
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ValueError(f"{path} is not a linear policy ({type(exc).__name__}: {exc})") from exc
