"""The benchmark scenarios: named, versioned data.

A :class:`Scenario` is nothing but data: the reference signal, the rider masses, the
disturbances (constructor arguments of :class:`segway_env.SegwayEnv`), the episode length and one
seed per episode. Every episode is reset with ``env.reset(seed=spec.seed, options=...)``, so the
random initial state, the sensor noise and random pushes of an episode are fixed by its seed and
every agent meets exactly the same episodes.

Scenarios (version 1 each)
--------------------------

==============  ==========================================================================
``step``        1 m cart-position step at the nominal 100 kg rider (paper Figs. 7–8).
``sine``        0.25 m sinusoids at 0.5, 1, 2, 4 rad/s, 20 s (paper Fig. 15); amplitude ratio
                and phase lag per frequency are fitted over ``t ≥ 8 s``.
``square``      1 m pulses, period 6 s, duty 0.5 (the paper's "pulses", Fig. 15).
``mass-sweep``  the 1 m step and a 0.25 m, 1 rad/s sine over rider masses 40–160 kg in steps
                of 20 kg (paper Figs. 17–20); masses outside the env's training range
                60–140 kg are marked.
``push``        hold ``r = 0`` under random pushes on the rider (Poisson, 0.5 /s, 200–400 N,
                0.15 s each).
``noise``       1 m step with sensor noise: ``SegwayMeasured-v0`` gets σ = (10 mm, 4 mrad) on
                ``(x, θ)``, twice its default; ``Segway-v0`` gets the same on ``(x, θ)`` and
                (0.02 m/s, 0.02 rad/s) on the rates (encoder / rate-gyro grade).
``delay``       1 m step with an actuation delay of 4 control periods (40 ms).
``saturation``  1 m step with the actuator saturated at 175 N (an LQR asks for ~470 N).
``tilt``        hold ``r = 0`` from a large initial tilt θ₀ ∈ {±0.2, ±0.3, ±0.35} rad (nonlinear).
``mass-step``   0.5 m, 1 rad/s sine; at t = 5 s the rider mass changes by +40 kg (cargo on) or
                −40 kg (cargo off) from 100 kg.
``rigid-body``  the episodes of ``step`` (same seeds) on pymunk bodies and joints
                (``SegwayRigid-v0``): the sim-to-sim column, ``docs/rigid_body.md``.
``rough-terrain`` 1 m step on a wheel rolling over 4 cm humps and 1 cm roughness
                (``SegwayWheeled-v0``, ``terrain="rough"``).
==============  ==========================================================================

Seeds are ``SEED_BASE[name] + i`` for the ``i``-th episode of *every* condition: common random
numbers, so the conditions of a scenario (rider masses, frequencies, tilts) start from the same
seeded initial states and a mass-sweep curve shows the mass, not the luck of the draw. No two
scenarios share a seed except ``rigid-body``, which replays ``step`` on purpose. Changing any
number of a scenario is a new ``version``.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from segway_env import (
    RIGID_IDS,
    WHEELED_IDS,
    MassStep,
    RandomPushes,
    Reference,
    SegwayParams,
    SineReference,
    SquareReference,
    StepReference,
)
from segway_env.params import MassRange

__all__ = [
    "BACKENDS",
    "MASS_GRID",
    "NOMINAL_MASS",
    "SCENARIOS",
    "SCENARIO_NAMES",
    "SEED_BASE",
    "TRAINING_RANGE",
    "EpisodeSpec",
    "Observe",
    "Scenario",
    "get_scenario",
    "scenario_with_episodes",
]

Observe = Literal["state", "measured"]
Backend = Literal["lagrangian", "rigid", "wheeled"]
#: The physics a scenario runs on, and each backend's map from an agent's env id to the id it runs.
BACKENDS: dict[str, Mapping[str, str]] = {
    "lagrangian": {"Segway-v0": "Segway-v0", "SegwayMeasured-v0": "SegwayMeasured-v0"},
    "rigid": RIGID_IDS,
    "wheeled": WHEELED_IDS,
}

#: Rider mass the classical agents are designed for, kg (paper Table 1).
NOMINAL_MASS = SegwayParams().m
#: The rider-mass range ``Segway-v0`` trains on (the env's default ``rider_mass_range``), kg.
TRAINING_RANGE = MassRange(60.0, 140.0)
#: The evaluator's rider-mass grid, kg: wider than the training range on purpose, to separate in-range from out-of-range behaviour.
MASS_GRID: tuple[float, ...] = (40.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0)
#: Sine frequencies of the ``sine`` scenario, rad/s, and its amplitude, m.
SINE_OMEGAS: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0)
SINE_AMPLITUDE = 0.25
#: Start of the window over which a sinusoid's steady response is fitted, s.
SINE_FIT_START = 8.0

#: First seed of each scenario; episode ``i`` of a condition uses ``SEED_BASE[name] + i``.
SEED_BASE: dict[str, int] = {
    "step": 10_000,
    "sine": 20_000,
    "square": 30_000,
    "mass-sweep": 40_000,
    "push": 50_000,
    "noise": 60_000,
    "delay": 70_000,
    "saturation": 80_000,
    "tilt": 90_000,
    "mass-step": 100_000,
    "rigid-body": 10_000,  # = step's: the same episodes on the other physics
    "rough-terrain": 110_000,
}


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


def _fmt(v: float) -> str:
    return f"{v:g}"


def _repeat(name: str, n: int, conditions: Sequence[tuple[str, dict[str, Any]]]) -> tuple[EpisodeSpec, ...]:
    """``n`` seeded episodes per condition: episode ``i`` of every condition has seed ``SEED_BASE[name] + i``."""
    if n > 1000:
        raise ValueError(f"at most 1000 episodes per condition (the seed spacing of SEED_BASE), got {n}")
    out = []
    for label, kw in conditions:
        for i in range(n):
            out.append(EpisodeSpec(seed=SEED_BASE[name] + i, condition=label, **kw))
    return tuple(out)


def _build(n: int | None = None) -> dict[str, Scenario]:
    """All scenarios; ``n`` overrides the number of seeds per condition."""

    def k(default: int) -> int:
        return default if n is None else n

    step = StepReference(1.0)
    hold = StepReference(0.0)
    nominal = {"rider_mass": NOMINAL_MASS}
    sine_1 = SineReference(SINE_AMPLITUDE, 1.0)
    scen = [
        Scenario(
            "step",
            1,
            "1 m cart-position step, nominal 100 kg rider",
            _repeat("step", k(8), [("m=100 kg", {**nominal, "reference": step})]),
            paper="Figs. 7-8",
        ),
        Scenario(
            "sine",
            1,
            f"{SINE_AMPLITUDE:g} m sinusoids at {', '.join(map(_fmt, SINE_OMEGAS))} rad/s, 20 s",
            _repeat(
                "sine",
                k(2),
                [
                    (f"ω={_fmt(w)} rad/s", {**nominal, "reference": SineReference(SINE_AMPLITUDE, w)})
                    for w in SINE_OMEGAS
                ],
            ),
            duration=20.0,
            paper="Fig. 15",
        ),
        Scenario(
            "square",
            1,
            "1 m pulses, period 6 s, duty 0.5",
            _repeat("square", k(8), [("m=100 kg", {**nominal, "reference": SquareReference(1.0, 6.0, 0.5)})]),
            paper="Fig. 15 (pulses)",
        ),
        Scenario(
            "mass-sweep",
            1,
            "1 m step and 0.25 m 1 rad/s sine over rider masses 40-160 kg",
            _repeat(
                "mass-sweep",
                k(1),
                [(f"step m={_fmt(m)} kg", {"rider_mass": m, "reference": step}) for m in MASS_GRID]
                + [(f"sine m={_fmt(m)} kg", {"rider_mass": m, "reference": sine_1}) for m in MASS_GRID],
            ),
            paper="Figs. 17-20",
        ),
        Scenario(
            "push",
            1,
            "hold r = 0 under random pushes on the rider (0.5/s, 200-400 N, 0.15 s)",
            _repeat("push", k(8), [("m=100 kg", {**nominal, "reference": hold})]),
            env_kwargs={"pushes": RandomPushes(rate=0.5, force_range=(200.0, 400.0), duration=0.15)},
        ),
        Scenario(
            "noise",
            1,
            "1 m step with sensor noise (10 mm, 4 mrad on x, θ; 0.02 on the rates of Segway-v0)",
            _repeat("noise", k(8), [("m=100 kg", {**nominal, "reference": step})]),
            observe_kwargs={
                "measured": {"sensor_noise_std": (0.01, 0.004)},
                "state": {"sensor_noise_std": (0.01, 0.02, 0.004, 0.02)},
            },
        ),
        Scenario(
            "delay",
            1,
            "1 m step with a 4-period (40 ms) actuation delay",
            _repeat("delay", k(8), [("m=100 kg", {**nominal, "reference": step})]),
            env_kwargs={"actuation_delay": 4},
        ),
        Scenario(
            "saturation",
            1,
            "1 m step with the actuator saturated at 175 N",
            _repeat("saturation", k(8), [("m=100 kg", {**nominal, "reference": step})]),
            env_kwargs={"force_limit": 175.0},
        ),
        Scenario(
            "tilt",
            1,
            "hold r = 0 from an initial tilt of ±0.2, ±0.3, ±0.35 rad",
            _repeat(
                "tilt",
                k(1),
                [
                    (f"θ0={_fmt(th)} rad", {**nominal, "reference": hold, "initial_state": (0.0, 0.0, th, 0.0)})
                    for th in (-0.35, -0.3, -0.2, 0.2, 0.3, 0.35)
                ],
            ),
        ),
        Scenario(
            "mass-step",
            1,
            "0.5 m 1 rad/s sine; at 5 s the rider mass goes 100 → 140 kg (cargo on) or → 60 kg (off)",
            _repeat(
                "mass-step",
                k(4),
                [
                    (
                        f"{label} {d:+g} kg",
                        {
                            **nominal,
                            "reference": SineReference(0.5, 1.0),
                            "env_kwargs": {"mass_step": MassStep(5.0, d)},
                        },
                    )
                    for label, d in (("cargo on", 40.0), ("cargo off", -40.0))
                ],
            ),
        ),
    ]
    step_scenario = scen[0]
    scen += [
        replace(
            step_scenario,
            name="rigid-body",
            description="the step episodes (same seeds) on pymunk rigid-body physics (SegwayRigid-v0)",
            episodes=_repeat("rigid-body", k(8), [("m=100 kg", {**nominal, "reference": step})]),
            backend="rigid",
            paper="Figs. 7-8, on another simulator",
        ),
        Scenario(
            "rough-terrain",
            1,
            "1 m step on a wheel over 4 cm humps and 1 cm roughness (SegwayWheeled-v0, terrain='rough')",
            _repeat("rough-terrain", k(8), [("m=100 kg", {**nominal, "reference": step})]),
            env_kwargs={"terrain": "rough"},
            backend="wheeled",
            paper="§7 future work (rough terrain)",
        ),
    ]
    return {s.name: s for s in scen}


#: The registered scenarios, by name.
SCENARIOS: dict[str, Scenario] = _build()
SCENARIO_NAMES: tuple[str, ...] = tuple(SCENARIOS)


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``; an unknown name raises ``ValueError`` with "Did you mean …?".

    >>> get_scenario("step").version
    1
    >>> get_scenario("mass_sweep")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: unknown scenario 'mass_sweep'. Did you mean 'mass-sweep' or ...? Known scenarios: step, sine, ...
    """
    if not isinstance(name, str):
        raise TypeError(f"scenario name must be a str, got {type(name).__name__}")
    if name in SCENARIOS:
        return SCENARIOS[name]
    close = difflib.get_close_matches(name, SCENARIO_NAMES, n=3, cutoff=0.5)
    hint = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    raise ValueError(f"unknown scenario {name!r}.{hint} Known scenarios: {', '.join(SCENARIO_NAMES)}")


def scenario_with_episodes(scenario: Scenario, episodes_per_condition: int) -> Scenario:
    """The same scenario with ``episodes_per_condition`` seeds per condition (seeds keep their rule).

    The version is kept: only the number of samples changes, not the task.
    """
    if not isinstance(episodes_per_condition, int) or isinstance(episodes_per_condition, bool):
        raise TypeError(f"episodes_per_condition must be an int, got {episodes_per_condition!r}")
    if episodes_per_condition < 1:
        raise ValueError(f"episodes_per_condition must be >= 1, got {episodes_per_condition}; use e.g. 4")
    built = _build(episodes_per_condition)
    if scenario.name not in built:
        raise ValueError(
            f"scenario_with_episodes only rebuilds the registered scenarios {SCENARIO_NAMES}, got {scenario.name!r}; "
            "build a custom Scenario with its own episodes instead"
        )
    rebuilt = built[scenario.name]
    return replace(scenario, episodes=rebuilt.episodes)
