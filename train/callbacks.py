"""The evaluation callback of ``segway-train``: the shared evaluator scores the policy during training.

Every ``eval_freq`` env steps the current policy (deterministic actions, the *current*
``VecNormalize`` statistics copied and frozen) runs the evaluator's ``step``, ``mass-sweep`` and
``push`` scenarios with one seed per condition, and the callback logs the score against MRAC,
``J(MRAC) / J(agent)`` per scenario and their geometric mean, to TensorBoard
(``eval/score``, ``eval/<scenario>``) and to ``evaluations.json``. This is a quick training-time
check; the leaderboard's numbers come from ``segway-leaderboard``, with all seeds.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

from agents.sb3_agent import SB3Agent
from eval.registry import REFERENCE_AGENT, make_agent
from eval.runner import run_scenario
from eval.scenarios import get_scenario, scenario_with_episodes
from train.artefacts import write_json_atomic
from train.config import TrainConfig

__all__ = ["TRAINING_SCENARIOS", "evaluator_callbacks", "quick_score"]

#: The scenarios scored during training (one seed per condition).
TRAINING_SCENARIOS = ("step", "mass-sweep", "push")
_REFERENCE_COSTS: dict[str, float] = {}


def _mean_cost(agent: Any, name: str) -> float:
    run = run_scenario(agent, scenario_with_episodes(get_scenario(name), 1))
    return float(np.mean(run.costs))


def quick_score(agent: Any) -> dict[str, float]:
    """``J(MRAC) / J(agent)`` on :data:`TRAINING_SCENARIOS` (mean J over one seed per condition) and their geometric mean."""
    if not _REFERENCE_COSTS:
        reference = make_agent(REFERENCE_AGENT)
        _REFERENCE_COSTS.update({name: _mean_cost(reference, name) for name in TRAINING_SCENARIOS})
    scores = {name: _REFERENCE_COSTS[name] / _mean_cost(agent, name) for name in TRAINING_SCENARIOS}
    scores["score"] = math.exp(float(np.mean(np.log(list(scores.values())))))
    return scores


def evaluator_callbacks(cfg: TrainConfig, out: Path) -> list[Any]:
    """``[EvaluatorCallback]`` if ``cfg.eval_freq`` > 0, else ``[]``."""
    if cfg.eval_freq <= 0:
        return []

    class EvaluatorCallback(BaseCallback):
        """Scores the live policy with the shared evaluator every ``cfg.eval_freq`` env steps."""

        def __init__(self) -> None:
            super().__init__()
            self._next = 0
            self._path = out / "evaluations.json"

        def _on_training_start(self) -> None:
            self._next = (self.num_timesteps // cfg.eval_freq + 1) * cfg.eval_freq

        def _on_step(self) -> bool:
            if self.num_timesteps < self._next:
                return True
            self._next += cfg.eval_freq
            venv = self.model.get_env()
            normalizer = None
            if isinstance(venv, VecNormalize):
                normalizer = copy.copy(venv)  # shares the envs, not the statistics: those are frozen copies
                normalizer.obs_rms = copy.deepcopy(venv.obs_rms)
                normalizer.training = False
            agent = SB3Agent(
                self.model, cfg.env_id, normalizer, name=f"{cfg.algo}@{self.num_timesteps}", history=cfg.history
            )
            scores = quick_score(agent)
            for key, value in scores.items():
                self.logger.record(f"eval/{key}", value)
            history = json.loads(self._path.read_text()) if self._path.exists() else []
            history.append({"timesteps": int(self.num_timesteps), **scores})
            write_json_atomic(self._path, history)
            return True

    return [EvaluatorCallback()]
