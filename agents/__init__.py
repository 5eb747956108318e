"""Learned agents: stable-baselines3 models behind the shared :class:`baselines.Agent` protocol.

:class:`SB3Agent` loads a trained model with its ``VecNormalize`` statistics and predicts
deterministically; :mod:`agents.zoo` lists the trained agents shipped in ``agents/zoo/``.
"""

from __future__ import annotations

from agents.algorithms import ALGORITHMS
from agents.sb3_agent import AgentLoadError, SB3Agent

__all__ = ["ALGORITHMS", "AgentLoadError", "SB3Agent"]
