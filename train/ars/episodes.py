"""The episodes of an ARS run and the batched population that plays them.

:func:`draw_scenario` draws training (or validation) episodes as a :class:`eval.scenarios.Scenario`;
:func:`episode_costs` plays every candidate policy on them at once, one row block per policy, with
the evaluator's batched runner, so every candidate is charged exactly as the board charges an agent.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.linear_policy import LinearPolicyAgent
from eval.runner import run_scenario
from eval.scenarios import EpisodeSpec, Scenario
from segway_env.formulation import TrainingReferences
from segway_env.randomisation import CHILD_SEED_OFFSET, family_variants
from train.ars.config import BOARD_FAMILY_SHARES, MIXES, ARSConfig, FloatArray

__all__ = ["Population", "draw_scenario", "episode_costs"]


def draw_scenario(
    rng: np.random.Generator,
    n: int,
    copies: int,
    name: str,
    seed: int | None = None,
    observe: Any = "state",
    mix: str = "variants",
    sine_omega: tuple[float, float] = (0.3, 1.5),
) -> Scenario:
    """A :class:`eval.scenarios.Scenario` of ``n`` drawn training episodes, each repeated ``copies`` times.

    Episode ``i`` of copy ``j`` is row ``j·n + i`` of the batched run (the runner keeps episode
    order). Seeds are ``seed + i`` if given (validation), else ``2**40`` plus a draw of ``rng``.
    ``mix`` and ``sine_omega`` as in :class:`ARSConfig`.
    """
    variants = family_variants(observe)
    if mix == "board":
        count = {f: sum(v[0] == f for v in variants) for f in BOARD_FAMILY_SHARES}
        weights = np.array([BOARD_FAMILY_SHARES[f] / count[f] for f, _ in variants])
    elif mix == "variants":
        weights = np.ones(len(variants))
    else:
        raise ValueError(f"mix must be one of {MIXES}, got {mix!r}")
    refs = TrainingReferences(sine_omega=sine_omega)
    draws = []
    for i in range(n):
        family, kwargs = variants[int(rng.choice(len(variants), p=weights / weights.sum()))]
        mass = float(rng.uniform(40.0, 160.0))
        reference, initial = refs.draw(rng)
        ep_seed = seed + i if seed is not None else CHILD_SEED_OFFSET + int(rng.integers(1 << 32))
        start = None if initial is None else (initial[0], initial[1], initial[2], initial[3])
        draws.append((family, kwargs, mass, reference, start, ep_seed))
    episodes = tuple(
        EpisodeSpec(
            seed=ep_seed,
            rider_mass=mass,
            reference=ref,
            condition=f"c{j} e{i} {fam}",
            initial_state=init,
            env_kwargs=kw,
        )
        for j in range(copies)
        for i, (fam, kw, mass, ref, init, ep_seed) in enumerate(draws)
    )
    return Scenario(
        name,
        1,
        "training episodes of train.ars (not a benchmark scenario)",
        episodes,
        duration=10.0,
        observes=(observe,),
    )


class Population(LinearPolicyAgent):
    """One linear policy per row block: rows ``j·n … (j+1)·n − 1`` act with ``weights[j]``; logs feature moments."""

    def __init__(self, weights: FloatArray, n: int, scale: FloatArray, cfg: ARSConfig) -> None:
        super().__init__(
            np.repeat(weights, n, axis=0),
            scale,
            cfg.observe,
            "ars-population",
            cfg.history,
            cfg.filters,
        )
        self.count = 0
        self.total = np.zeros(len(scale))
        self.total_sq = np.zeros(len(scale))

    def act(self, features: NDArray[np.float64]) -> NDArray[np.float32]:
        self.count += len(features)
        self.total += features.sum(axis=0)
        self.total_sq += (features * features).sum(axis=0)
        a: NDArray[np.float32] = np.clip(np.sum((features / self.scale) * self.weights, axis=1), -1.0, 1.0).astype(
            np.float32
        )
        return a[:, None]


def episode_costs(
    weights: FloatArray, scenario: Scenario, n: int, scale: FloatArray, cfg: ARSConfig
) -> tuple[FloatArray, Population, int]:
    """``J`` of every policy's ``n`` episodes ``(policies, n)``, the population (for its moments) and the env steps."""
    pop = Population(weights, n, scale, cfg)
    steps = [0]
    run = run_scenario(pop, scenario, progress=lambda k: steps.__setitem__(0, steps[0] + k))
    return np.asarray(run.costs, dtype=np.float64).reshape(len(weights), n), pop, steps[0]
