"""The learnable formulation ``Segway-v1`` / ``SegwayMeasured-v1``: wrappers over the ``-v0`` env.

The physics, the reference signals, the disturbances and the evaluator's ``J`` are those of
``-v0``; ``-v1`` changes only what a learner sees and is paid:

- **Observation in error coordinates** (:func:`v1_features`, a pure function of the ``-v0``
  observation, so an agent trained on ``-v1`` runs on the ``-v0`` env of any scenario by applying
  it to what that env observes):

  ``Segway-v1``: ``[x − r, ẋ − ṙ, θ, θ̇, ṙ, x]``; ``SegwayMeasured-v1``: ``[y_x − r, y_θ, ṙ, y_x]``
  (``y`` the noisy measurements). ``x`` stays in for the track limit.
- **Reward** ``−reward_scale · c · dt`` (default ``reward_scale = 1 / dt = 100``: ``−c`` per
  control period) and ``−fall_penalty`` on a fall or track exit (default 200, the reward of 2 s
  at 1 m of position error), plus, with ``fall_cost_rate > 0``, ``reward_scale · fall_cost_rate``
  per s of the ``horizon`` the fall cut off: with ``fall_cost_rate = 10`` (the evaluator's
  ``FALL_COST_RATE``) and ``fall_penalty = 0`` the return of an episode of ``horizon`` s is
  exactly ``−reward_scale · J``, whether or not it falls.
- **Training references** (:class:`TrainingReferences`): when neither ``reset(options=...)`` nor
  the constructor sets the reference, each episode draws one like the scored ones (steps of
  ±0.2–1.5 m at a random time, held; sines in the trackable band; pulses; holding ``r = 0``),
  and with probability ``tilt_probability`` a large initial tilt, up to the ``tilt`` scenario's.
- **Domain randomisation** (``randomise=True``, :mod:`segway_env.randomisation`): every episode
  runs one of the board's disturbance families (pushes, sensor noise, actuation delay, force
  limit, mass steps) with a rider mass drawn from ``rider_mass_range``.

Every ``-v0`` constructor keyword is accepted and passed on, so the evaluator's scenarios
configure ``-v1`` exactly as ``-v0``; ``reset(seed=s, options=o)`` of ``-v1`` with a reference
in ``o`` resets the ``-v0`` env with the same seed and options, and the observation is
:func:`v1_features` of the ``-v0`` one, bit for bit.

Version History
---------------
- v1: error-coordinate observations, reward scale, fall penalty of 2 s of 1 m error (or J's
  charge for the lost time, ``fall_cost_rate``), training references drawn like the scored ones,
  optional domain randomisation.
- v0: the paper's formulation (:class:`segway_env.SegwayEnv`), unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from segway_env.env import SegwayEnv
from segway_env.references import Reference, ShiftedReference, SineReference, SquareReference, StepReference

__all__ = [
    "BASE_IDS",
    "DEFAULT_FALL_PENALTY",
    "DEFAULT_REWARD_SCALE",
    "TrainingReferences",
    "V1Formulation",
    "make_segway_v1",
    "v1_features",
]

ObsArray = NDArray[np.float32]

#: Each id with ``-v1`` observations (the ``-v1`` ids and the training task ``SegwayTrain-v0``,
#: :mod:`segway_env.train_task`) and the ``-v0`` id whose env (and observation) it is built on.
BASE_IDS: dict[str, str] = {
    "Segway-v1": "Segway-v0",
    "SegwayMeasured-v1": "SegwayMeasured-v0",
    "SegwayTrain-v0": "Segway-v0",
}
#: ``-c`` per control period at ``dt = 0.01`` s.
DEFAULT_REWARD_SCALE = 100.0
#: The reward of 2 s at 1 m of position error (``c = 1`` per s) at the default scale.
DEFAULT_FALL_PENALTY = 200.0
_FAMILIES = ("step", "sine", "square", "hold")


def v1_features(obs: NDArray[Any], observe: Literal["state", "measured"]) -> ObsArray:
    """The ``-v1`` observation of a batch (or one) ``-v0`` observation, float32.

    >>> v1_features(np.array([1.5, 0.2, 0.01, 0.0, 1.0, 0.1], dtype=np.float32), "state").tolist()
    [0.5, 0.10000000149011612, 0.009999999776482582, 0.0, 0.10000000149011612, 1.5]
    """
    o = np.asarray(obs, dtype=np.float32)
    if observe == "state":
        if o.shape[-1] != 6:
            raise ValueError(f"a Segway-v0 observation has 6 entries, got shape {o.shape}")
        x, xd, th, thd, r, rd = (o[..., i] for i in range(6))
        return np.stack([x - r, xd - rd, th, thd, rd, x], axis=-1)
    if observe == "measured":
        if o.shape[-1] != 4:
            raise ValueError(f"a SegwayMeasured-v0 observation has 4 entries, got shape {o.shape}")
        y, yth, r, rd = (o[..., i] for i in range(4))
        return np.stack([y - r, yth, rd, y], axis=-1)
    raise ValueError(f"observe must be 'state' or 'measured', got {observe!r}")


def _range(name: str, value: tuple[float, float], low: float = 0.0) -> tuple[float, float]:
    lo, hi = (float(v) for v in value)
    if not (math.isfinite(lo) and math.isfinite(hi) and low <= lo <= hi):
        raise ValueError(f"TrainingReferences.{name} must be (low, high) with {low:g} <= low <= high, got {value!r}")
    return lo, hi


@dataclass(frozen=True)
class TrainingReferences:
    """The per-episode reference distribution of ``-v1`` training (drawn only when nothing sets one).

    Attributes
    ----------
    weights : (step, sine, square, hold)
        Relative probabilities of the families.
    step_amplitude : (low, high)
        ``|amplitude|`` of a step, m (sign drawn ±); the step comes at a time uniform in
        ``step_time`` s and is held.
    sine_amplitude, sine_omega : (low, high)
        Amplitude (m) and frequency (rad/s) of a sine, uniform; a random phase.
    square_amplitude, square_period : (low, high)
        Pulses of duty 0.5: amplitude (m, sign ±) and period (s).
    tilt_probability, tilt : float, (low, high)
        Probability of a large initial tilt ``|θ₀|`` uniform in ``tilt`` rad (sign ±, the rest
        of the state 0); otherwise the env's own small random start.
    position_offset : (low, high)
        ``|o|`` of a shift of the whole reference along the track, m (sign ±, uniform; the cart
        still starts near 0, so the episode opens with a step of ``o`` at ``t = 0``). It makes the
        absolute position ``x`` independent of the tracking error ``x − r``: without it the two
        are equal on every hold episode and on a step until it comes, and a policy can lean on
        ``x`` (drive back towards 0) at no training cost. ``(0, 0)`` (the default) shifts nothing
        and draws nothing.
    """

    weights: tuple[float, float, float, float] = (0.45, 0.2, 0.15, 0.2)
    step_amplitude: tuple[float, float] = (0.2, 1.5)
    step_time: tuple[float, float] = (0.0, 4.0)
    sine_amplitude: tuple[float, float] = (0.1, 0.5)
    sine_omega: tuple[float, float] = (0.3, 1.5)
    square_amplitude: tuple[float, float] = (0.5, 1.2)
    square_period: tuple[float, float] = (6.0, 12.0)
    tilt_probability: float = 0.15
    tilt: tuple[float, float] = (0.1, 0.38)
    position_offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        w = np.asarray(self.weights, dtype=np.float64)
        if w.shape != (4,) or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
            raise ValueError(
                f"TrainingReferences.weights must be 4 finite weights >= 0 (step, sine, square, hold) "
                f"with a positive sum, got {self.weights!r}"
            )
        for name in ("step_amplitude", "step_time", "sine_amplitude", "square_amplitude", "tilt", "position_offset"):
            _range(name, getattr(self, name))
        _range("sine_omega", self.sine_omega, low=1e-6)
        _range("square_period", self.square_period, low=1e-6)
        if not 0.0 <= self.tilt_probability <= 1.0:
            raise ValueError(f"TrainingReferences.tilt_probability must lie in [0, 1], got {self.tilt_probability!r}")

    def draw(self, rng: np.random.Generator) -> tuple[Reference, list[float] | None]:
        """One episode's reference and initial state (``None``: the env's own draw), from ``rng``."""
        w = np.asarray(self.weights, dtype=np.float64)
        family = _FAMILIES[int(rng.choice(4, p=w / w.sum()))]
        sign = 1.0 if rng.random() < 0.5 else -1.0
        reference: Reference
        if family == "step":
            reference = StepReference(sign * rng.uniform(*self.step_amplitude), float(rng.uniform(*self.step_time)))
        elif family == "sine":
            reference = SineReference(
                float(rng.uniform(*self.sine_amplitude)),
                float(rng.uniform(*self.sine_omega)),
                float(rng.uniform(0.0, 2 * math.pi)),
            )
        elif family == "square":
            reference = SquareReference(
                sign * rng.uniform(*self.square_amplitude), float(rng.uniform(*self.square_period))
            )
        else:
            reference = StepReference(0.0)
        initial = None
        if rng.random() < self.tilt_probability:
            tilt_sign = 1.0 if rng.random() < 0.5 else -1.0
            initial = [0.0, 0.0, tilt_sign * float(rng.uniform(*self.tilt)), 0.0]
        if self.position_offset[1] > 0:  # drawn last: the draws above are those of an unshifted episode
            offset_sign = 1.0 if rng.random() < 0.5 else -1.0
            reference = ShiftedReference(reference, offset_sign * float(rng.uniform(*self.position_offset)))
        return reference, initial


class V1Formulation(gym.Wrapper[ObsArray, NDArray[np.float32], ObsArray, NDArray[np.float32]]):
    """Error-coordinate observation, scaled reward with a fall penalty, training references.

    Wraps a :class:`segway_env.SegwayEnv` built with ``fall_penalty=0`` (or a
    :class:`segway_env.randomisation.FamilyEnv` of them); see the module docstring.
    """

    def __init__(
        self,
        env: gym.Env[ObsArray, NDArray[np.float32]],
        observe: Literal["state", "measured"],
        *,
        reward_scale: float = DEFAULT_REWARD_SCALE,
        fall_penalty: float = DEFAULT_FALL_PENALTY,
        training_references: TrainingReferences | None = None,
        fall_cost_rate: float = 0.0,
        horizon: float = 10.0,
    ) -> None:
        super().__init__(env)
        if not (isinstance(reward_scale, (int, float)) and math.isfinite(reward_scale) and reward_scale > 0):
            raise ValueError(f"reward_scale must be a finite number > 0, got {reward_scale!r}; e.g. 100.0")
        if not (isinstance(fall_penalty, (int, float)) and math.isfinite(fall_penalty) and fall_penalty >= 0):
            raise ValueError(f"fall_penalty must be a finite number >= 0, got {fall_penalty!r}; e.g. 200.0")
        if not (isinstance(fall_cost_rate, (int, float)) and math.isfinite(fall_cost_rate) and fall_cost_rate >= 0):
            raise ValueError(
                f"fall_cost_rate must be a finite number >= 0 (cost per s of lost time), got {fall_cost_rate!r}; "
                "e.g. 10.0, the evaluator's FALL_COST_RATE"
            )
        if training_references is not None and not isinstance(training_references, TrainingReferences):
            raise TypeError(f"training_references must be a TrainingReferences or None, got {training_references!r}")
        self.observe = observe
        self.reward_scale = float(reward_scale)
        self.fall_penalty = float(fall_penalty)
        self.training_references = training_references
        self.fall_cost_rate = float(fall_cost_rate)
        self.horizon = float(horizon)
        base = env.observation_space
        if not isinstance(base, spaces.Box):
            raise TypeError(f"V1Formulation needs a Box observation space, got {base}")
        lim = base.high.astype(np.float64)
        if observe == "state":  # [x, ẋ, θ, θ̇, r, ṙ] -> [x − r, ẋ − ṙ, θ, θ̇, ṙ, x]
            high = np.array([lim[0] + lim[4], lim[1] + lim[5], lim[2], lim[3], lim[5], lim[0]])
        else:  # [y, y_θ, r, ṙ] -> [y − r, y_θ, ṙ, y]
            high = np.array([lim[0] + lim[2], lim[1], lim[3], lim[0]])
        self.observation_space = spaces.Box(-high.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self._rng = np.random.default_rng()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsArray, dict[str, Any]]:
        if seed is not None:
            # Its own stream, distinct from the inner env's (which gets the same seed as in -v0).
            self._rng = np.random.default_rng([seed, 1013])
        opts = dict(options or {})
        if self.training_references is not None and "reference" not in opts:
            reference, initial = self.training_references.draw(self._rng)
            opts["reference"] = reference
            if initial is not None and "initial_state" not in opts:
                opts["initial_state"] = initial
        obs, info = self.env.reset(seed=seed, options=opts or options)
        return v1_features(obs, self.observe), info

    def step(self, action: NDArray[np.float32]) -> tuple[ObsArray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        shaped = self.reward_scale * float(reward)
        if terminated:
            lost = max(self.horizon - float(info["time"]), 0.0)  # J's charge for the time a fall cuts off
            shaped -= self.fall_penalty + self.reward_scale * self.fall_cost_rate * lost
        return v1_features(obs, self.observe), shaped, terminated, truncated, info


_UNSET: Any = object()


def make_segway_v1(
    *,
    observe: Literal["state", "measured"] = "state",
    reward_scale: float = DEFAULT_REWARD_SCALE,
    fall_penalty: float = DEFAULT_FALL_PENALTY,
    training_references: TrainingReferences | None = _UNSET,
    fall_cost_rate: float = 0.0,
    randomise: bool = False,
    reference: str | Reference | None = None,
    **v0_kwargs: Any,
) -> V1Formulation:
    """The entry point of ``Segway-v1`` / ``SegwayMeasured-v1``: every ``-v0`` keyword plus the ``-v1`` ones.

    ``training_references`` defaults to :class:`TrainingReferences` ``()`` unless ``reference`` is
    given (then that reference is used, as in ``-v0``); ``randomise=True`` draws one of the board's
    disturbance families per episode (:func:`segway_env.randomisation.board_families`).
    """
    if not isinstance(randomise, bool):
        raise TypeError(f"randomise must be a bool, got {randomise!r}")
    if reference is not None:
        if training_references is not _UNSET and training_references is not None:
            raise ValueError(
                "pass either reference= (a fixed reference, as in -v0) or training_references=, not both; "
                "set training_references=None with a fixed reference"
            )
        training_references = None
        v0_kwargs["reference"] = reference
    elif training_references is _UNSET:
        training_references = TrainingReferences()
    base: gym.Env[ObsArray, NDArray[np.float32]]
    if randomise:
        from segway_env.randomisation import FamilyEnv, board_families

        base = FamilyEnv(board_families(observe, **v0_kwargs))
    else:
        base = SegwayEnv(observe=observe, fall_penalty=0.0, **v0_kwargs)
    return V1Formulation(
        base,
        observe,
        reward_scale=reward_scale,
        fall_penalty=fall_penalty,
        training_references=training_references,
        fall_cost_rate=fall_cost_rate,
        horizon=float(v0_kwargs.get("horizon", 10.0)),
    )
