"""``python -m train.step_check``: the 1 m step at several rider masses, each agent's ``J`` against a reference agent.

The check of the zoo's tracking bar (a learned agent tracks the 1 m step with
``J ≤ 1.1 × J(lqr)`` at 60, 100 and 140 kg and never falls): every agent runs the ``step m=<m> kg``
episodes of the ``mass-sweep`` scenario (its seeds, ``episodes`` per mass) with the shared
evaluator, and the table gives mean ``J``, falls and the ratio to the first agent. An evaluation,
not a selection: nothing here feeds back into training or checkpoint choice.

Example::

    python -m train.step_check --agents lqr sac-v1 --masses 60 100 140 --episodes 8
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from agents.linear_policy import POLICY_FILE, LinearPolicyAgent
from eval.registry import resolve_agent
from eval.runner import run_scenario
from eval.scenarios import get_scenario, scenario_with_episodes

__all__ = ["main", "step_table"]


def step_table(agents: list[str], masses: list[float], episodes: int) -> list[dict[str, Any]]:
    """One row per (agent, mass): mean J, its std over episodes, the number of falls, the ratio to ``agents[0]``."""
    base = scenario_with_episodes(get_scenario("mass-sweep"), episodes)
    wanted = {f"step m={m:g} kg" for m in masses}
    specs = tuple(e for e in base.episodes if e.condition in wanted)
    missing = wanted - {e.condition for e in specs}
    if missing:
        raise ValueError(f"masses must be on the mass-sweep grid (40-160 kg in steps of 20), got {sorted(missing)}")
    scenario = replace(base, episodes=specs)
    rows: list[dict[str, Any]] = []
    reference: dict[str, float] = {}
    for name in agents:
        if (Path(name) / POLICY_FILE).is_file():  # a train.ars run directory
            agent: Any = LinearPolicyAgent.load(name)
        else:
            agent = resolve_agent(name)
        run = run_scenario(agent, scenario)
        for cond in sorted(wanted, key=lambda c: float(c.split("=")[1].split()[0])):
            eps = [e for e in run.episodes if e.spec.condition == cond]
            costs = np.asarray([float(e.metrics["J"]) for e in eps])
            mean = float(costs.mean())
            reference.setdefault(cond, mean)
            rows.append(
                {
                    "agent": name,
                    "condition": cond,
                    "episodes": len(eps),
                    "J_mean": mean,
                    "J_std": float(costs.std()),
                    "falls": int(sum(bool(e.metrics["fell"]) for e in eps)),
                    "ratio_to_first": mean / reference[cond],
                }
            )
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.step_check", description=__doc__)
    p.add_argument(
        "--agents",
        nargs="+",
        required=True,
        help="agents (registered names, run dirs, train.ars run dirs); first = reference",
    )
    p.add_argument("--masses", nargs="+", type=float, default=[60.0, 100.0, 140.0], help="rider masses, kg")
    p.add_argument("--episodes", type=int, default=8, help="seeds per mass (default 8)")
    args = p.parse_args(argv)
    try:
        rows = step_table(args.agents, args.masses, args.episodes)
    except ValueError as exc:
        print(f"train.step_check: error: {exc}", file=sys.stderr)
        return 2
    print("| agent | condition | episodes | mean J | std J | falls | J / J(first) |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['agent']} | {r['condition']} | {r['episodes']} | {r['J_mean']:.3f} | {r['J_std']:.3f} "
            f"| {r['falls']} | {r['ratio_to_first']:.3f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
