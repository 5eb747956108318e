"""A learned linear policy on the ``-v1`` error coordinates (trained by :mod:`train.ars`).

``a = clip(w · (f / scale), −1, 1)`` with ``f = v1_features(observation)``
(:func:`segway_env.formulation.v1_features`) and ``scale`` the feature scales frozen at the end of
training. The agent declares the ``-v0`` id, so it runs every scenario and backend; a run
directory holds ``linear_policy.json`` (``weights``, ``scale``, ``observe``) and ``run.json``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from segway_env.formulation import v1_features

__all__ = ["POLICY_FILE", "LinearPolicyAgent"]

POLICY_FILE = "linear_policy.json"


class LinearPolicyAgent:
    """``predict`` of a linear policy on the ``-v1`` features of ``-v0`` observations (stateless, batched)."""

    def __init__(
        self,
        weights: NDArray[np.float64],
        scale: NDArray[np.float64],
        observe: Literal["state", "measured"] = "state",
        name: str = "linear",
    ) -> None:
        w = np.asarray(weights, dtype=np.float64)
        sc = np.asarray(scale, dtype=np.float64)
        dim = 6 if observe == "state" else 4
        if w.shape != (dim,) or sc.shape != (dim,):
            raise ValueError(
                f"weights and scale must each have {dim} entries for observe={observe!r}, got {w.shape} and {sc.shape}"
            )
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(sc)) and np.all(sc > 0)):
            raise ValueError("weights must be finite and scale finite and > 0")
        self.weights, self.scale, self.observe, self.name = w, sc, observe, name
        self.env_id = "Segway-v0" if observe == "state" else "SegwayMeasured-v0"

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
        f = v1_features(obs[None] if single else obs, self.observe).astype(np.float64)
        action = np.clip((f / self.scale) @ self.weights, -1.0, 1.0).astype(np.float32)[:, None]
        return (action[0] if single else action), None

    def to_dict(self) -> dict[str, Any]:
        """What ``linear_policy.json`` holds."""
        return {"weights": self.weights.tolist(), "scale": self.scale.tolist(), "observe": self.observe}

    @classmethod
    def load(cls, directory: str | Path, name: str | None = None) -> LinearPolicyAgent:
        """The agent of ``directory/linear_policy.json``."""
        path = Path(directory) / POLICY_FILE
        if not path.is_file():
            raise ValueError(f"{path} is missing: a linear-policy run directory needs {POLICY_FILE}")
        try:
            data = json.loads(path.read_text())
            return cls(
                np.asarray(data["weights"]), np.asarray(data["scale"]), data["observe"], name or path.parent.name
            )
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ValueError(f"{path} is not a linear policy ({type(exc).__name__}: {exc})") from exc
