"""Domain randomisation over the board's disturbance families, without touching the env's internals.

:class:`FamilyEnv` holds one :class:`segway_env.SegwayEnv` per disturbance configuration
(:func:`board_families`: nominal, random pushes, sensor noise, actuation delay, force limit,
mass steps; each configured through its constructor keywords) and runs every episode on one of
them, drawn from its own seeded generator. The rider mass is drawn per episode by the chosen env
(``rider_mass_range``, default 40–160 kg here: the evaluator's whole mass grid), the reference
and large initial tilts by :class:`segway_env.formulation.V1Formulation` on top.

Seeds: ``FamilyEnv.reset(seed=s)`` seeds its chooser with ``s``; each child env is seeded, at its
first episode after that, with ``2**40`` plus a draw of the chooser, so no training episode reuses the random stream of
an evaluator scenario (seeds below 200 000) or of a validation suite (seeds of
:data:`VALIDATION_SEED` onwards, below 2**40).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from segway_env.disturbances import MassStep, RandomPushes
from segway_env.env import SegwayEnv

__all__ = ["CHILD_SEED_OFFSET", "FAMILY_NAMES", "VALIDATION_SEED", "FamilyEnv", "board_families", "family_variants"]

ObsArray = NDArray[np.float32]
#: Child envs are seeded with values at or above this: disjoint from scenario and validation seeds.
CHILD_SEED_OFFSET = 1 << 40
#: First seed of the ``-v1`` validation suite (:mod:`train.validation`); scenario seeds stay below 200 000.
VALIDATION_SEED = 3_000_000

#: The families of :func:`board_families`, in order, with the settings of each variant.
FAMILY_NAMES = ("nominal", "push", "noise", "delay", "saturation", "mass-step")


def family_variants(observe: Literal["state", "measured"]) -> list[tuple[str, dict[str, Any]]]:
    """``(family, constructor keywords)`` of every variant of the board's disturbance families.

    Variants cover and bracket the scored settings: pushes of 150–450 N (scored 200–400 N),
    twice the default sensor noise (the ``noise`` scenario's), delays of 2 and 4 periods, force
    limits of 175 N and 250 N, and ±40 kg mass steps at 3 s and 5 s; ``nominal`` twice.
    """
    noise = (0.01, 0.02, 0.004, 0.02) if observe == "state" else (0.01, 0.004)
    return [
        ("nominal", {}),
        ("nominal", {}),
        ("push", {"pushes": RandomPushes(rate=0.5, force_range=(150.0, 450.0), duration=0.15)}),
        ("noise", {"sensor_noise_std": noise}),
        ("delay", {"actuation_delay": 2}),
        ("delay", {"actuation_delay": 4}),
        ("saturation", {"force_limit": 175.0}),
        ("saturation", {"force_limit": 250.0}),
        ("mass-step", {"mass_step": MassStep(5.0, 40.0)}),
        ("mass-step", {"mass_step": MassStep(3.0, -40.0)}),
    ]


def board_families(observe: Literal["state", "measured"], **v0_kwargs: Any) -> list[tuple[str, SegwayEnv]]:
    """``(family, env)`` for every variant of :func:`family_variants`, each built with ``v0_kwargs``."""
    kwargs = {"rider_mass_range": (40.0, 160.0), **v0_kwargs, "observe": observe, "fall_penalty": 0.0}
    variants = family_variants(observe)
    for _, extra in variants:
        clash = sorted(set(extra) & set(v0_kwargs))
        if clash:
            raise ValueError(
                f"randomise=True sets {clash} itself (the disturbance families); drop them from the constructor "
                "keywords or use randomise=False"
            )
    return [(name, SegwayEnv(**kwargs, **extra)) for name, extra in variants]


class FamilyEnv(gym.Env[ObsArray, NDArray[np.float32]]):
    """One episode at a time on one of several configured envs (same spaces), chosen per episode.

    ``info["family"]`` names the chosen family; ``reset(options=...)`` is passed to the chosen
    env, except the key ``"family"`` (a name of :data:`FAMILY_NAMES`), which fixes the family.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - Gymnasium API

    def __init__(self, envs: Sequence[tuple[str, SegwayEnv]]) -> None:
        if not envs:
            raise ValueError("FamilyEnv needs at least one (family, env) pair")
        self.families = [name for name, _ in envs]
        self.envs = [env for _, env in envs]
        first = self.envs[0]
        for name, env in envs:
            if env.observation_space != first.observation_space or env.action_space != first.action_space:
                raise ValueError(f"FamilyEnv: family {name!r} has other spaces than {self.families[0]!r}")
        self.observation_space = first.observation_space
        self.action_space = first.action_space
        self.dt = first.dt
        self._active = 0
        self._seeded = [False] * len(self.envs)

    @property
    def active(self) -> SegwayEnv:
        """The env of the current episode."""
        return self.envs[self._active]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsArray, dict[str, Any]]:
        super().reset(seed=seed)
        opts = dict(options or {})
        family = opts.pop("family", None)
        if family is None:
            self._active = int(self.np_random.integers(len(self.envs)))
        else:
            choices = [i for i, f in enumerate(self.families) if f == family]
            if not choices:
                raise ValueError(f"options['family'] must be one of {sorted(set(self.families))}, got {family!r}")
            self._active = choices[int(self.np_random.integers(len(choices)))]
        if seed is not None:
            self._seeded = [False] * len(self.envs)
        child_seed = None
        if not self._seeded[self._active]:  # first episode of this child since the last seeded reset
            child_seed = CHILD_SEED_OFFSET + int(self.np_random.integers(1 << 32))
            self._seeded[self._active] = True
        obs, info = self.active.reset(seed=child_seed, options=opts or None)
        info["family"] = self.families[self._active]
        return obs, info

    def step(self, action: NDArray[np.float32]) -> tuple[ObsArray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.active.step(action)
        info["family"] = self.families[self._active]
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        for env in self.envs:
            env.close()
