"""The data types of a benchmark scenario: :class:`EpisodeSpec` and :class:`Scenario`.

A :class:`Scenario` is nothing but data: the reference signal, the rider masses, the
disturbances (constructor arguments of :class:`segway_env.SegwayEnv`), the episode length and one
seed per episode. The registered scenarios are built in :mod:`eval.scenarios`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from segway_env import ENV_IDS, RIGID_IDS, WHEELED_IDS, Reference, SegwayParams, StepReference
from segway_env.params import MassRange

__all__ = ["BACKENDS", "NOMINAL_MASS", "TRAINING_RANGE", "EpisodeSpec", "Observe", "Scenario"]

Observe = Literal["state", "measured"]
Backend = Literal["lagrangian", "rigid", "wheeled"]
#: The physics a scenario runs on, and each backend's map from an agent's env id to the id it runs.
BACKENDS: dict[str, Mapping[str, str]] = {
    "lagrangian": {env_id: env_id for env_id in ENV_IDS},
    "rigid": RIGID_IDS,
    "wheeled": WHEELED_IDS,
}

#: Rider mass the classical agents are designed for, kg (paper Table 1).
NOMINAL_MASS = SegwayParams().m
#: The rider-mass range ``Segway-v0`` trains on (the env's default ``rider_mass_range``), kg.
TRAINING_RANGE = MassRange(60.0, 140.0)


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode of a scenario.

    Attributes
    ----------
    seed : int
        Passed to ``env.reset(seed=...)``: fixes the initial state, noise and random pushes.
    rider_mass : float
        Rider mass at the start of the episode, kg.
    reference : Reference
        Cart-position reference ``r(t)`` (m).
    condition : str
        The condition the episode belongs to (``"m=40 kg"``, ``"ω=2 rad/s"``); episodes of one
        condition differ only by their seed.
    initial_state : tuple of 4 floats or None
        ``[x, ẋ, θ, θ̇]`` in SI units; ``None`` lets the env draw it from the seed (±0.05).
    env_kwargs : Mapping
        Constructor arguments of :class:`segway_env.SegwayEnv` for this episode only (they
        override the scenario's).
    """

    seed: int
    rider_mass: float
    reference: Reference
    condition: str
    initial_state: tuple[float, float, float, float] | None = None
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ValueError(f"EpisodeSpec.seed must be an integer >= 0, got {self.seed!r}")
        if not (math.isfinite(self.rider_mass) and self.rider_mass > 0):
            raise ValueError(f"EpisodeSpec.rider_mass must be a finite mass > 0 kg, got {self.rider_mass!r}")

    @property
    def in_training_range(self) -> bool:
        """Whether the rider mass lies in :data:`TRAINING_RANGE`."""
        return TRAINING_RANGE.contains(self.rider_mass)

    def reset_options(self) -> dict[str, Any]:
        """The ``options`` of ``env.reset`` for this episode."""
        options: dict[str, Any] = {"rider_mass": self.rider_mass, "reference": self.reference}
        if self.initial_state is not None:
            options["initial_state"] = list(self.initial_state)
        return options


@dataclass(frozen=True)
class Scenario:
    """A named, versioned benchmark task (data only).

    Attributes
    ----------
    name, version : str, int
        Identity; results are comparable only within one ``(name, version)``.
    description : str
        One line for the leaderboard.
    episodes : tuple of EpisodeSpec
        The episodes, in a fixed order.
    duration : float
        Episode length, s (``duration / dt`` control periods; a fall ends it earlier).
    env_kwargs : Mapping
        Constructor arguments shared by every episode (disturbances).
    observe_kwargs : Mapping
        Extra constructor arguments per observation type (``"state"`` / ``"measured"``), e.g.
        the sensor noise, so each agent runs on the env its observation needs.
    paper : str
        Where the paper shows the corresponding experiment.
    """

    name: str
    version: int
    description: str
    episodes: tuple[EpisodeSpec, ...]
    duration: float = 10.0
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    observe_kwargs: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    paper: str = ""
    observes: tuple[Observe, ...] = ("state", "measured")
    backend: Backend = "lagrangian"

    def __post_init__(self) -> None:
        if not self.episodes:
            raise ValueError(f"Scenario {self.name!r} needs at least one episode")
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"Scenario.duration must be > 0 s, got {self.duration!r}")
        seeds = [(e.condition, e.seed) for e in self.episodes]
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"Scenario {self.name!r} repeats a (condition, seed) pair; give each episode its own seed")
        if not self.observes or set(self.observes) - {"state", "measured"}:
            raise ValueError(
                f"Scenario.observes must be a non-empty tuple of 'state' / 'measured', got {self.observes!r}"
            )
        unknown = set(self.observe_kwargs) - {"state", "measured"}
        if unknown:
            raise ValueError(f"Scenario.observe_kwargs keys must be 'state' or 'measured', got {sorted(unknown)}")
        if self.backend not in BACKENDS:
            raise ValueError(f"Scenario.backend must be one of {list(BACKENDS)}, got {self.backend!r}")

    def env_id_for(self, env_id: str) -> str:
        """The registered id that runs an agent declared for ``env_id`` on this scenario's physics.

        >>> from eval.scenarios import get_scenario
        >>> get_scenario("rigid-body").env_id_for("SegwayMeasured-v0")
        'SegwayRigidMeasured-v0'
        """
        ids = BACKENDS[self.backend]
        if env_id not in ids:
            raise ValueError(f"env_id must be one of {list(ids)} for backend {self.backend!r}, got {env_id!r}")
        return ids[env_id]

    def supports(self, observe: str) -> bool:
        """Whether an agent observing ``observe`` (``"state"`` or ``"measured"``) can run this scenario."""
        return observe in self.observes

    @property
    def moving_reference(self) -> bool:
        """Whether any episode's reference moves (anything but holding ``r = 0``): tracking is scored."""
        return any(not (isinstance(e.reference, StepReference) and e.reference.amplitude == 0.0) for e in self.episodes)

    @property
    def conditions(self) -> tuple[str, ...]:
        """The distinct conditions, in episode order."""
        return tuple(dict.fromkeys(e.condition for e in self.episodes))

    def env_config(self, observe: Observe, episode: EpisodeSpec) -> dict[str, Any]:
        """Constructor arguments of the env that runs ``episode`` for an agent observing ``observe``."""
        return {**self.env_kwargs, **self.observe_kwargs.get(observe, {}), **episode.env_kwargs}

    def manifest(self) -> dict[str, Any]:
        """A JSON-ready description of the scenario (for the leaderboard's manifest)."""
        return {
            "name": self.name,
            "version": self.version,
            "description": self.description,
            "duration_s": self.duration,
            "paper": self.paper,
            "observes": list(self.observes),
            "backend": self.backend,
            "env_ids": dict(BACKENDS[self.backend]),
            "env_kwargs": {k: repr(v) for k, v in self.env_kwargs.items()},
            "observe_kwargs": {o: {k: repr(v) for k, v in kw.items()} for o, kw in self.observe_kwargs.items()},
            "episodes": [
                {
                    "seed": e.seed,
                    "condition": e.condition,
                    "rider_mass_kg": e.rider_mass,
                    "in_training_range": e.in_training_range,
                    "reference": repr(e.reference),
                    "initial_state": None if e.initial_state is None else list(e.initial_state),
                    "env_kwargs": {k: repr(v) for k, v in e.env_kwargs.items()},
                }
                for e in self.episodes
            ],
        }
