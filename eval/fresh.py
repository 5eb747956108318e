"""Fresh seeds: every scenario re-run on seeds drawn at run time, disjoint from the published ones.

The published seeds (``SEED_BASE[name] + i``, :mod:`eval.scenarios`) are fixed so boards can be
compared; a policy tuned to them would score well there and nowhere else. So the board also runs
every scenario on fresh seeds, drawn from the operating system's entropy (:func:`draw_entropy`,
recorded in the manifest so the draw can be replayed with ``--fresh-entropy``), and shows each
row's fresh-seed score beside its published one.

- Fresh seeds lie in ``[FRESH_SEED_MIN, 2**63)``: above every published seed and above the
  tuning seeds (``>= 1_000_000``) the project's recipes use, so they never coincide with either.
- Each scenario draws its own seeds from ``default_rng([entropy, crc32(name)])``; episode ``i``
  of every condition shares seed ``i`` (common random numbers, as on the published seeds).
- The conditions are the scenario's own (each condition's episode with only the seed replaced),
  so a fresh run is the same task; by default with a quarter of the published seeds per
  condition (:func:`default_fresh_episodes`) to keep the board's time.
"""

from __future__ import annotations

import math
import secrets
import zlib
from dataclasses import replace

import numpy as np

from eval.scenario import EpisodeSpec, Scenario

__all__ = ["FRESH_SEED_MIN", "default_fresh_episodes", "draw_entropy", "fresh_scenario", "fresh_seeds"]

#: The smallest fresh seed (published seeds are below 2**20, tuning seeds from 1_000_000 up).
FRESH_SEED_MIN = 2**32
_FRESH_SEED_END = 2**63
#: Default fresh seeds per condition: this fraction of the published count, at least :data:`_MIN_FRESH`.
_FRESH_FRACTION = 0.25
_MIN_FRESH = 2


def draw_entropy() -> int:
    """A 63-bit number from the operating system's entropy (:mod:`secrets`)."""
    return secrets.randbits(63)


def _check_count(name: str, value: object, low: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return value


def fresh_seeds(entropy: int, scenario: str, n: int) -> tuple[int, ...]:
    """``n`` distinct seeds in ``[FRESH_SEED_MIN, 2**63)`` for ``scenario``, fixed by ``entropy``.

    >>> s = fresh_seeds(12345, "step", 3)
    >>> len(set(s)), min(s) >= FRESH_SEED_MIN, s == fresh_seeds(12345, "step", 3)
    (3, True, True)
    """
    _check_count("entropy", entropy, 0)
    _check_count("n", n, 1)
    rng = np.random.default_rng([entropy, zlib.crc32(scenario.encode())])
    seeds: dict[int, None] = {}
    while len(seeds) < n:
        seeds.setdefault(int(rng.integers(FRESH_SEED_MIN, _FRESH_SEED_END)), None)
    return tuple(seeds)


def default_fresh_episodes(scenario: Scenario) -> int:
    """Fresh seeds per condition by default: a quarter of the scenario's published ones, at least 2."""
    per_condition = max(sum(e.condition == c for e in scenario.episodes) for c in scenario.conditions)
    return max(_MIN_FRESH, math.ceil(_FRESH_FRACTION * per_condition))


def fresh_scenario(scenario: Scenario, seeds: tuple[int, ...]) -> Scenario:
    """``scenario`` with each condition's episodes replaced by one episode per seed in ``seeds``.

    Every fresh episode of a condition is its first published episode with only the seed changed
    (the initial state, noise and pushes the env draws follow the new seed).
    """
    if not seeds:
        raise ValueError(f"fresh_scenario needs at least one seed for {scenario.name!r}")
    if min(seeds) < FRESH_SEED_MIN:
        raise ValueError(f"fresh seeds must be >= FRESH_SEED_MIN = {FRESH_SEED_MIN}, got {min(seeds)}")
    first: dict[str, EpisodeSpec] = {}
    for e in scenario.episodes:
        first.setdefault(e.condition, e)
    return replace(scenario, episodes=tuple(replace(e, seed=s) for e in first.values() for s in seeds))
