"""The zoo: trained agents shipped in this folder, one sub-folder per agent.

Each entry ``agents/zoo/<name>/`` holds ``model.zip``, ``vecnormalize.pkl`` (if trained with
normalisation), ``run.json`` (algo, env id, seed, steps, wall time, commit, packages),
``config.yaml``, ``training_curve.png`` and ``evaluation.json``; a linear-policy entry
(:mod:`train.ars`) holds ``linear_policy.json`` instead of the model and statistics, and ``-v1``
entries add ``seeds.json`` (every seed's board row at shipping) and ``seeds/seed<k>/`` (the other
seeds' policies, which the board scores beside the shipped one: :mod:`eval.seeds`). ``make zoo`` re-trains the ``-v0`` entries;
``agents/zoo/RECIPE.md`` has the commands of every entry.
"""

from __future__ import annotations

from pathlib import Path

from agents.linear_policy import LinearPolicyAgent
from agents.sb3_agent import AgentLoadError, SB3Agent

__all__ = ["ZOO_DIR", "load_zoo_agent", "zoo_names"]

ZOO_DIR = Path(__file__).resolve().parent


def zoo_names() -> list[str]:
    """Names of the shipped entries (folders with a ``run.json``), sorted."""
    return sorted(p.name for p in ZOO_DIR.iterdir() if (p / "run.json").is_file())


def load_zoo_agent(name: str) -> SB3Agent | LinearPolicyAgent:
    """Load the zoo entry ``name`` as an agent."""
    names = zoo_names()
    if name not in names:
        import difflib

        close = difflib.get_close_matches(name, names, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise AgentLoadError(f"no zoo agent {name!r}; shipped: {names}{hint}")
    from agents.linear_policy import POLICY_FILE

    if (ZOO_DIR / name / POLICY_FILE).is_file():  # a linear policy (train.ars), not an SB3 model
        return LinearPolicyAgent.load(ZOO_DIR / name, name=name)
    return SB3Agent.load(ZOO_DIR / name, name=name)
