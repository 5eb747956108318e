"""The benchmark scenarios: named, versioned data, designed from the plant.

Every episode is reset with ``env.reset(seed=spec.seed, options=...)``, so the random initial
state, the sensor noise and random pushes of an episode are fixed by its seed and every agent meets
exactly the same episodes. The data types are in :mod:`eval.scenario`.

This file is over 400 lines on purpose: it is the scenario table, and each scenario's numbers
stand beside the reasoning that chose them (below), so a change of one shows the other.

Why these references (numbers from ``eval.frequency`` at the nominal 100 kg rider)
-----------------------------------------------------------------------------------
The upright plant's cart-position transfer ``x/F`` has a right-half-plane zero at ±2.39 rad/s
(:func:`segway_env.dynamics.linearize`): to move the cart forward the base must first back off to
tip the rider, so no causal controller tracks much faster than that, whatever its gains. The
controllers the board is normalised to are slower still: the discrete LQR of the env's own cost
weights has its dominant closed-loop poles at −1.18 ± 0.77j rad/s, and with the paper's Eq. 59
reference law ``u = −K s + K_r r`` (the MRAC reference model's law) the tracking error
``|1 − T_x(jω)|`` is 0.36 at 0.25 rad/s, 0.50 at 0.35 rad/s, 0.71 at 0.5 rad/s and reaches **1 at
0.74 rad/s**: above that, following a sinusoid costs more position error than ignoring it. The
old ``sine`` frequencies 2 and 4 rad/s lay beyond the RHP zero, where not tracking is optimal,
and the old 6 s square wave's 3 s pulses cost a tracker about as much as ignoring them.
So every moving reference below is one that pays to follow:

- sinusoids at 0.25, 0.35 and 0.5 rad/s, inside the band where ``|1 − T_x| ≤ 0.71`` for the
  Eq. 59 law (and ``≤ 0.25`` for the LQR with the ``ṙ`` feed-forward), each frequency a condition;
- pulses 10 s long (the LQR's 2 % settling time is 2.9 s), 0.5 m and 1 m (a rider stepping
  forward half a metre or a metre), each amplitude a condition;
- 1 m steps, held 10 s.

Scenarios (version 2 each, ``push`` version 3, the new ``tilt-edge`` and ``heavy-step`` version 1)
---------------------------------------------------------------------------------------------------

Version 1 of the older scenarios pooled conditions and used references other than the ones above.

==============  ==========================================================================
``step``        1 m cart-position step at the nominal 100 kg rider (paper Figs. 7–8), 32 seeds.
``sine``        0.5 m sinusoids at 0.25, 0.35, 0.5 rad/s (paper Fig. 15, slower), 20 s, 11 seeds
                per frequency; amplitude ratio and phase lag are fitted over ``t ≥ 8 s``.
``square``      0.5 m and 1 m pulses, period 20 s, duty 0.5, 20 s (the paper's "pulses",
                Fig. 15), 16 seeds per amplitude.
``mass-sweep``  the 1 m step and a 0.5 m, 0.35 rad/s sine over rider masses 40–160 kg in steps
                of 20 kg (paper Figs. 17–20), 3 seeds per (reference, mass); masses outside the
                env's training range 60–140 kg are marked.
``push``        hold ``r = 0`` under random pushes on the rider (Poisson, 0.5 /s, 200–400 N,
                0.15 s each), 256 seeds (version 3; version 2 had 32, see below).
``noise``       1 m step with sensor noise: ``SegwayMeasured-v0`` gets σ = (10 mm, 4 mrad) on
                ``(x, θ)``, twice its default; ``Segway-v0`` gets the same on ``(x, θ)`` and
                (0.02 m/s, 0.02 rad/s) on the rates (encoder / rate-gyro grade), 32 seeds.
``delay``       1 m step with an actuation delay of 4 control periods (40 ms), 32 seeds.
``saturation``  1 m step with the actuator saturated at 175 N (an LQR asks for ~470 N), 32 seeds.
``tilt``        hold ``r = 0`` from a large initial tilt θ₀ ∈ {±0.2, ±0.3, ±0.35} rad
                (nonlinear), 6 seeds per tilt.
``mass-step``   0.5 m, 0.35 rad/s sine; at t = 5 s the rider mass changes by +40 kg (cargo on)
                or −40 kg (cargo off) from 100 kg, 16 seeds each.
``tilt-edge``   hold ``r = 0`` from ``θ0 = ±f θ_lim(m)`` at rest, just past the LQR's recovery limit
                (below), at 100 and 140 kg (version 1), 8 seeds per condition.
``heavy-step``  a long step from rest for heavy riders, the shortest the LQR cannot finish: 2.3 m at
                150 kg, 2.1 m at 160 kg (version 1), 8 seeds per condition.
``rigid-body``  the episodes of ``step`` (same seeds) on pymunk bodies and joints
                (``SegwayRigid-v0``): the sim-to-sim column, ``docs/rigid_body.md``.
``rough-terrain`` 1 m step on a wheel rolling over 4 cm humps and 1 cm roughness
                (``SegwayWheeled-v0``, ``terrain="rough"``), 32 seeds.
==============  ==========================================================================

``rigid-body`` and ``rough-terrain`` are not in :data:`DEFAULT_SCENARIOS`: pymunk steps one env
per episode (about 0.4 ms a period), so their 32 seeds cost about 13 s per agent each, more than
the whole default board's budget allows for eleven agents; name them (or ``all``) to run them.

Past the linear regime: ``tilt-edge`` and ``heavy-step``
-------------------------------------------------------
The other scenarios stay where linear feedback is near-optimal. These two are designed from the
plant's limit (:mod:`eval.plant_limits`): full force ``F_max`` stops a rider tilted ``θ`` from
rest only while ``θ < θ_lim(m) = atan(F_max / ((M + m) g))`` (0.434 rad at 100 kg, 0.374 at
120, 0.328 at 140, 0.292 at 160 kg with 500 N), and the nominal LQR, which saturates, overshoots
and falls backwards, fails well inside it. Each condition is the first point of a fixed grid at
which the nominal LQR (``lqr``) no longer recovers, found by simulating the LQR alone (no other
agent was looked at), the grid being 0.01 θ_lim in tilt and 5 cm in step length:

- ``tilt-edge``: ``f`` = 0.87 at the nominal 100 kg and 0.90 at 140 kg, the heaviest rider of the
  training range, both signs (θ0 = ±0.378, ±0.295 rad): between the LQR's recovery limit and the
  physical one.
- ``heavy-step``: 2.3 m at 150 kg and 2.1 m at 160 kg, from rest: at or near the 2.21 m at which
  the LQR's first force ``|K_1| A`` reaches 500 N (:func:`eval.plant_limits.lqr_saturating_step`),
  so the linear law is clipped from the start while ``θ_lim`` shrinks with the rider's mass.

The masses are where the normaliser still recovers at that grid point: at 120 kg (tilt) and at
130–140 kg (step) MRAC falls at the same grid point as the LQR, and a scenario whose normaliser
falls cannot be scored (below).

Both start from a fixed state, so the condition is exactly the one chosen (the seeds change only
the sensor noise of agents that have some). They are *hard*: the LQR and ``lqr-ff`` (the same
feedback) drop every rider. They stay *recoverable* and *scorable*: the grid point is inside the
physical limit, and the normaliser (MRAC, whose reference model asks for less) keeps every rider,
so a controller that ignores the reference or does nothing still scores far below 1 (a scenario
where the normaliser falls would score any probe near 1). ``tests/eval/test_hard_scenarios.py``
checks each condition against the rule.

Why ``push`` has 256 seeds: an episode's cost is set by how many pushes it draws (Poisson, 5 on
average), so the per-episode costs spread widely and, for an agent that also pays a sensor-noise
floor, the MRAC-relative ratio of 32 pooled episodes was the board's least precise number (its
interval is on the board, ``score_ci``). Eight times the seeds shrink that interval by about
``√8 ≈ 2.8``; ``push`` is among the board's cheapest scenarios to run.

Seeds are ``SEED_BASE[name] + i`` for the ``i``-th episode of *every* condition: common random
numbers, so the conditions of a scenario (rider masses, frequencies, tilts) start from the same
seeded initial states and a mass-sweep curve shows the mass, not the luck of the draw; the
bootstrap of :mod:`eval.scoring` resamples these seed positions. No two scenarios share a seed
except ``rigid-body``, which replays ``step`` on purpose. Changing any number of a scenario is a
new ``version``, and results of different versions are never mixed.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from eval.plant_limits import tilt_limit
from eval.scenario import BACKENDS, NOMINAL_MASS, TRAINING_RANGE, EpisodeSpec, Observe, Scenario
from segway_env import MassStep, RandomPushes, SineReference, SquareReference, StepReference

__all__ = [
    "BACKENDS",
    "DEFAULT_SCENARIOS",
    "HEAVY_STEPS",
    "MASS_GRID",
    "NOMINAL_MASS",
    "SCENARIOS",
    "SCENARIO_NAMES",
    "SEED_BASE",
    "SINE_AMPLITUDE",
    "SINE_FIT_START",
    "SINE_OMEGAS",
    "SLOW_SINE_OMEGA",
    "TILT_EDGE_FRACTIONS",
    "TRAINING_RANGE",
    "EpisodeSpec",
    "Observe",
    "Scenario",
    "get_scenario",
    "scenario_with_episodes",
]

#: The evaluator's rider-mass grid, kg: wider than the training range on purpose, to separate in-range from out-of-range behaviour.
MASS_GRID: tuple[float, ...] = (40.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0)
#: Sine frequencies of the ``sine`` scenario, rad/s (each a condition), and its amplitude, m.
SINE_OMEGAS: tuple[float, ...] = (0.25, 0.35, 0.5)
SINE_AMPLITUDE = 0.5
#: Frequency of the sines of ``mass-sweep`` and ``mass-step``, rad/s (``|1 − T_x| = 0.5`` for Eq. 59).
SLOW_SINE_OMEGA = 0.35
#: Pulse amplitudes of ``square`` (each a condition), m, and its period, s.
SQUARE_AMPLITUDES: tuple[float, ...] = (0.5, 1.0)
SQUARE_PERIOD = 20.0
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
    "tilt-edge": 120_000,
    "heavy-step": 130_000,
}
#: ``tilt-edge``: rider mass (kg) -> fraction f of :func:`eval.plant_limits.tilt_limit` (θ0 = ±f θ_lim).
TILT_EDGE_FRACTIONS: dict[float, float] = {100.0: 0.87, 140.0: 0.90}
#: ``heavy-step``: rider mass (kg) -> step length (m).
HEAVY_STEPS: dict[float, float] = {150.0: 2.3, 160.0: 2.1}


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
    slow_sine = SineReference(SINE_AMPLITUDE, SLOW_SINE_OMEGA)
    scen = [
        Scenario(
            "step",
            2,
            "1 m cart-position step, nominal 100 kg rider",
            _repeat("step", k(32), [("m=100 kg", {**nominal, "reference": step})]),
            paper="Figs. 7-8",
        ),
        Scenario(
            "sine",
            2,
            f"{SINE_AMPLITUDE:g} m sinusoids at {', '.join(map(_fmt, SINE_OMEGAS))} rad/s (each a condition), 20 s; "
            "inside the band where Eq. 59 tracking beats ignoring r (|1 − T| < 1 below 0.74 rad/s)",
            _repeat(
                "sine",
                k(11),
                [
                    (f"ω={_fmt(w)} rad/s", {**nominal, "reference": SineReference(SINE_AMPLITUDE, w)})
                    for w in SINE_OMEGAS
                ],
            ),
            duration=20.0,
            paper="Fig. 15 (slower)",
        ),
        Scenario(
            "square",
            2,
            f"{' and '.join(map(_fmt, SQUARE_AMPLITUDES))} m pulses (each a condition), period {SQUARE_PERIOD:g} s, "
            "duty 0.5, 20 s: 10 s pulses, 3x the LQR's settling time",
            _repeat(
                "square",
                k(16),
                [
                    (f"A={_fmt(a)} m", {**nominal, "reference": SquareReference(a, SQUARE_PERIOD, 0.5)})
                    for a in SQUARE_AMPLITUDES
                ],
            ),
            duration=20.0,
            paper="Fig. 15 (pulses)",
        ),
        Scenario(
            "mass-sweep",
            2,
            f"1 m step and {SINE_AMPLITUDE:g} m {SLOW_SINE_OMEGA:g} rad/s sine over rider masses 40-160 kg "
            "(each (reference, mass) a condition)",
            _repeat(
                "mass-sweep",
                k(3),
                [(f"step m={_fmt(m)} kg", {"rider_mass": m, "reference": step}) for m in MASS_GRID]
                + [(f"sine m={_fmt(m)} kg", {"rider_mass": m, "reference": slow_sine}) for m in MASS_GRID],
            ),
            paper="Figs. 17-20",
        ),
        Scenario(
            "push",
            3,
            "hold r = 0 under random pushes on the rider (0.5/s, 200-400 N, 0.15 s)",
            _repeat("push", k(256), [("m=100 kg", {**nominal, "reference": hold})]),
            env_kwargs={"pushes": RandomPushes(rate=0.5, force_range=(200.0, 400.0), duration=0.15)},
        ),
        Scenario(
            "noise",
            2,
            "1 m step with sensor noise (10 mm, 4 mrad on x, θ; 0.02 on the rates of Segway-v0)",
            _repeat("noise", k(32), [("m=100 kg", {**nominal, "reference": step})]),
            observe_kwargs={
                "measured": {"sensor_noise_std": (0.01, 0.004)},
                "state": {"sensor_noise_std": (0.01, 0.02, 0.004, 0.02)},
            },
        ),
        Scenario(
            "delay",
            2,
            "1 m step with a 4-period (40 ms) actuation delay",
            _repeat("delay", k(32), [("m=100 kg", {**nominal, "reference": step})]),
            env_kwargs={"actuation_delay": 4},
        ),
        Scenario(
            "saturation",
            2,
            "1 m step with the actuator saturated at 175 N",
            _repeat("saturation", k(32), [("m=100 kg", {**nominal, "reference": step})]),
            env_kwargs={"force_limit": 175.0},
        ),
        Scenario(
            "tilt",
            2,
            "hold r = 0 from an initial tilt of ±0.2, ±0.3, ±0.35 rad (each a condition)",
            _repeat(
                "tilt",
                k(6),
                [
                    (f"θ0={_fmt(th)} rad", {**nominal, "reference": hold, "initial_state": (0.0, 0.0, th, 0.0)})
                    for th in (-0.35, -0.3, -0.2, 0.2, 0.3, 0.35)
                ],
            ),
        ),
        Scenario(
            "mass-step",
            2,
            f"{SINE_AMPLITUDE:g} m {SLOW_SINE_OMEGA:g} rad/s sine; at 5 s the rider mass goes 100 → 140 kg "
            "(cargo on) or → 60 kg (off), each a condition",
            _repeat(
                "mass-step",
                k(16),
                [
                    (
                        f"{label} {d:+g} kg",
                        {**nominal, "reference": slow_sine, "env_kwargs": {"mass_step": MassStep(5.0, d)}},
                    )
                    for label, d in (("cargo on", 40.0), ("cargo off", -40.0))
                ],
            ),
        ),
        Scenario(
            "tilt-edge",
            1,
            "hold r = 0 from θ0 = ±f·θ_lim(m) at rest, past the LQR's recovery limit, inside the physical one "
            "θ_lim = atan(F_max / ((M + m) g)): f = "
            + ", ".join(f"{f:g} at {_fmt(m)} kg" for m, f in TILT_EDGE_FRACTIONS.items()),
            _repeat(
                "tilt-edge",
                k(8),
                [
                    (
                        f"m={_fmt(m)} kg θ0={sign * f * tilt_limit(m):+.3f} rad",
                        {
                            "rider_mass": m,
                            "reference": hold,
                            "initial_state": (0.0, 0.0, sign * f * tilt_limit(m), 0.0),
                        },
                    )
                    for m, f in TILT_EDGE_FRACTIONS.items()
                    for sign in (-1.0, 1.0)
                ],
            ),
        ),
        Scenario(
            "heavy-step",
            1,
            "a long step from rest for heavy riders, the shortest the LQR cannot finish: "
            + ", ".join(f"{a:g} m at {_fmt(m)} kg" for m, a in HEAVY_STEPS.items()),
            _repeat(
                "heavy-step",
                k(8),
                [
                    (
                        f"m={_fmt(m)} kg A={a:g} m",
                        {"rider_mass": m, "reference": StepReference(a), "initial_state": (0.0, 0.0, 0.0, 0.0)},
                    )
                    for m, a in HEAVY_STEPS.items()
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
            episodes=_repeat("rigid-body", k(32), [("m=100 kg", {**nominal, "reference": step})]),
            backend="rigid",
            paper="Figs. 7-8, on another simulator",
        ),
        Scenario(
            "rough-terrain",
            2,
            "1 m step on a wheel over 4 cm humps and 1 cm roughness (SegwayWheeled-v0, terrain='rough')",
            _repeat("rough-terrain", k(32), [("m=100 kg", {**nominal, "reference": step})]),
            env_kwargs={"terrain": "rough"},
            backend="wheeled",
            paper="§7 future work (rough terrain)",
        ),
    ]
    return {s.name: s for s in scen}


#: The registered scenarios, by name.
SCENARIOS: dict[str, Scenario] = _build()
SCENARIO_NAMES: tuple[str, ...] = tuple(SCENARIOS)
#: The scenarios of the default board: every one on the Lagrangian model (the pymunk ones are opt-in).
DEFAULT_SCENARIOS: tuple[str, ...] = tuple(n for n, s in SCENARIOS.items() if s.backend == "lagrangian")


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``; an unknown name raises ``ValueError`` with "Did you mean …?".

    >>> get_scenario("step").version
    2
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
