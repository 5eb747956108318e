"""``SegwayTrain-v0``: the training task of the learned agents, the evaluator's objective made learnable.

The physics, references, disturbances and observation are those of ``Segway-v1``
(:mod:`segway_env.formulation`: error coordinates ``[x − r, ẋ − ṙ, θ, θ̇, ṙ, x]``, training
references drawn like the scored ones, with ``randomise=True`` the board's disturbance families);
what changes is the reward. Every control period the rider is up pays

.. math::

    r_k = \\text{reward\\_scale} \\cdot \\Delta t \\cdot (b - c_k),

an *alive bonus* ``b`` per s minus the evaluator's cost rate ``c_k`` (the ``-v0`` reward is
``−c_k Δt``), and a fall ends the episode with no further charge. With ``b`` equal to the
evaluator's fall charge :data:`ALIVE_BONUS` (``eval.metrics.FALL_COST_RATE``, 10 per s), the
return of an episode of ``N`` planned periods that ran ``K`` of them is

.. math::

    G = \\text{reward\\_scale} \\cdot (b K \\Delta t - \\sum_k c_k \\Delta t)
      = \\text{reward\\_scale} \\cdot (b N \\Delta t - J),

fall or not (``J`` as in :mod:`eval.metrics`): maximising the return is minimising ``J``, and
no reward depends on the time left, which the policy does not observe (``Segway-v1``'s
``fall_cost_rate`` charges the lost time at the fall, a reward of up to ``−9 000`` from a state
that also costs ``0`` one episode later). Rewards are bounded per period by
``reward_scale · Δt · b`` above; the default :data:`TRAIN_REWARD_SCALE` makes that ``1``.

``reward="exp"`` pays instead the bounded

.. math::

    r_k = \\exp(-c_k) \\in (0, 1]

per period (``c_k`` the evaluator's cost rate per s, as above; no ``alive_bonus`` or
``reward_scale``): Markov, positive while the rider is up, so a fall ends the episode's positive
rewards and nothing else. Its return is not an affine function of ``J`` (it saturates for large
``c``), but it needs no return normalisation and leaves the tracking term unshrunk; which form a
recipe trains on is in ``train/hyperparams`` and ``agents/zoo/RECIPE.md``.

``start_margin=f`` draws only episodes a full force could recover: an episode whose initial tilt
``|θ₀|`` is at least ``f · θ_lim`` (:meth:`segway_env.SegwayParams.tilt_limit` of its rider mass
and its force, ``max_force`` or a smaller ``force_limit``) is redrawn whole (family, mass,
reference and start) from the continuing streams, so every episode is one that a controller can
keep and a fall is always the policy's. ``None`` (the default) keeps every draw, doomed ones
included.

``residual="lqr-ff"`` makes it the task of a *residual* (hybrid) policy: the applied normalised
action is ``clip(a_base(o) + residual_scale · a, −1, 1)``, ``a`` the policy's action and
``a_base(o)`` the ``lqr-ff`` law on the observation ``o`` the policy was given
(:class:`baselines.residual.ResidualLaw`), so a policy whose action is 0 is ``lqr-ff``. The
action space stays ``[−1, 1]``; ``info["base_action"]`` is the base law's unclipped action.

The class is a :class:`gymnasium.Env` of its own (``gym.make("SegwayTrain-v0").unwrapped`` has
the registered observation and reward), built around a ``Segway-v1`` env that it steps.

Version History
---------------
- v0: alive bonus equal to the evaluator's fall charge (or ``reward="exp"``, ``exp(−c)`` per
  period), error coordinates, training references, board disturbance families per episode by
  default; ``start_margin`` (off by default) redraws episodes that start beyond recovery;
  ``residual`` (off by default) adds a classical base law to the policy's action.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from baselines.residual import ResidualLaw
from segway_env.env import SegwayEnv
from segway_env.formulation import TrainingReferences, make_segway_v1
from segway_env.randomisation import FamilyEnv

__all__ = ["ALIVE_BONUS", "MAX_REDRAWS", "REWARDS", "TRAIN_REWARD_SCALE", "SegwayTrainEnv"]

ObsArray = NDArray[np.float32]
#: Alive bonus per s of upright time: the evaluator's ``FALL_COST_RATE`` (``eval.metrics``).
ALIVE_BONUS = 10.0
#: ``reward_scale · Δt · ALIVE_BONUS = 1`` at ``Δt = 0.01`` s: at most 1 per control period.
TRAIN_REWARD_SCALE = 10.0
#: The reward forms: ``"alive"`` (``reward_scale · Δt · (b − c)``) and ``"exp"`` (``exp(−c)``).
REWARDS = ("alive", "exp")
#: ``start_margin``: redraws of one reset before it gives up with an error.
MAX_REDRAWS = 100


def _positive(name: str, value: Any, example: str) -> float:
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}; e.g. {example}")
    return float(value)


def _references_from(fields: dict[str, Any]) -> TrainingReferences:
    """:class:`TrainingReferences` from a dict of some of its fields (lists become tuples)."""
    known = {f.name for f in dataclasses.fields(TrainingReferences)}
    unknown = sorted(set(fields) - known)
    if unknown:
        raise ValueError(f"training_references: unknown fields {unknown}; the fields are {sorted(known)}")
    kwargs: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}
    return TrainingReferences(**kwargs)


class SegwayTrainEnv(gym.Env[ObsArray, NDArray[np.float32]]):
    """The training task (module docstring) over a ``Segway-v1`` env.

    Parameters
    ----------
    observe : "state" or "measured"
        ``Segway-v1`` or ``SegwayMeasured-v1`` observations.
    reward : "alive" or "exp"
        ``reward_scale · Δt · (b − c)`` (default) or ``exp(−c)`` per period (module docstring).
    alive_bonus : float
        ``b``, reward per s of upright time before scaling (default :data:`ALIVE_BONUS`).
    reward_scale : float
        Multiplies the per-s reward ``b − c`` (default :data:`TRAIN_REWARD_SCALE`).
    randomise : bool
        One of the board's disturbance families per episode (default ``True``).
    training_references : TrainingReferences, dict or None
        Per-episode references (default :class:`TrainingReferences` ``()``); a dict gives some of
        its fields (``{"tilt_probability": 0.3}``, as a YAML recipe writes it), the rest default.
    start_margin : float in (0, 1] or None
        Redraw an episode whose ``|θ₀| ≥ start_margin · θ_lim`` (module docstring); ``None`` keeps all.
    residual : "lqr-ff" or None
        The base law of a residual policy (module docstring); ``None`` (default): the action is applied as is.
    residual_scale : float in (0, 1]
        ``s``: the policy's action moves the base law's by at most ``s`` (only with ``residual``).
    **v0_kwargs
        Every ``Segway-v0`` keyword (``dt``, ``horizon``, ``reference``, ``rider_mass_range``, ...).
    """

    metadata: dict[str, Any] = SegwayEnv.metadata

    def __init__(
        self,
        observe: Literal["state", "measured"] = "state",
        render_mode: str | None = None,
        *,
        reward: Literal["alive", "exp"] = "alive",
        alive_bonus: float = ALIVE_BONUS,
        reward_scale: float = TRAIN_REWARD_SCALE,
        randomise: bool = True,
        training_references: TrainingReferences | dict[str, Any] | None = None,
        start_margin: float | None = None,
        residual: str | None = None,
        residual_scale: float = 1.0,
        **v0_kwargs: Any,
    ) -> None:
        if residual is None and residual_scale != 1.0:
            raise ValueError(f"residual_scale={residual_scale!r} needs residual='lqr-ff'; set residual or drop it")
        if residual is not None and observe != "state":
            raise ValueError(f"residual={residual!r} needs observe='state' (the base law reads the full state)")
        #: The base law under the policy's action (``None``: no residual).
        self.residual = None if residual is None else ResidualLaw(residual, residual_scale)
        self._obs: ObsArray | None = None
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}; e.g. reward='exp'")
        if reward == "exp" and (alive_bonus != ALIVE_BONUS or reward_scale != TRAIN_REWARD_SCALE):
            raise ValueError("reward='exp' takes no alive_bonus or reward_scale (it is exp(-c) per period); drop them")
        self.reward = reward
        if start_margin is not None and not (
            isinstance(start_margin, (int, float)) and not isinstance(start_margin, bool) and 0 < start_margin <= 1
        ):
            raise ValueError(
                f"start_margin must be a fraction of the tilt limit in (0, 1] or None, got {start_margin!r}; "
                "e.g. start_margin=0.9"
            )
        self.start_margin = None if start_margin is None else float(start_margin)
        self.alive_bonus = _positive("alive_bonus", alive_bonus, "10.0, the evaluator's FALL_COST_RATE")
        self.reward_scale = _positive("reward_scale", reward_scale, "10.0")
        if isinstance(training_references, dict):
            training_references = _references_from(training_references)
        refs: dict[str, Any] = {}
        if "reference" not in v0_kwargs:
            refs["training_references"] = training_references or TrainingReferences()
        elif training_references is not None:
            raise ValueError("pass either reference= or training_references=, not both")
        # reward_scale 1: the inner reward is the -v0 one, −c·dt, and a fall adds nothing to it.
        self._inner = make_segway_v1(
            observe=observe,
            reward_scale=1.0,
            fall_penalty=0.0,
            fall_cost_rate=0.0,
            randomise=randomise,
            render_mode=render_mode,
            **refs,
            **v0_kwargs,
        )
        self.dt = float(self._inner.get_wrapper_attr("dt"))
        self.render_mode = render_mode
        self.metadata = {**SegwayEnv.metadata, "render_fps": max(1, round(1.0 / self.dt))}
        self.observation_space = self._inner.observation_space
        self.action_space = self._inner.action_space

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsArray, dict[str, Any]]:
        super().reset(seed=seed)
        obs, info = self._inner.reset(seed=seed, options=options)
        self._obs = obs
        if self.start_margin is None:
            return obs, info
        for _ in range(MAX_REDRAWS):
            if abs(float(info["state"][2])) < self.start_margin * self._tilt_limit():
                return obs, info
            obs, info = self._inner.reset(options=options)  # the streams go on: a fresh draw
            self._obs = obs
        raise RuntimeError(
            f"start_margin={self.start_margin}: {MAX_REDRAWS} draws in a row started beyond recovery; "
            "raise start_margin, lower the training tilts or the rider masses"
        )

    def _base(self) -> SegwayEnv:
        """The ``Segway-v0`` env that runs the current episode."""
        base = self._inner.env
        if isinstance(base, FamilyEnv):
            return base.active
        if not isinstance(base, SegwayEnv):
            raise TypeError(f"SegwayTrainEnv runs a Segway-v0 env, found {type(base).__name__}")
        return base

    def _tilt_limit(self) -> float:
        """θ_lim of the current episode: its rider mass and its force (``force_limit`` if smaller)."""
        base = self._base()
        limit = base.config.force_limit
        force = base.config.max_force if limit is None else min(limit, base.config.max_force)
        return base.params.with_rider_mass(base.rider_mass).tilt_limit(force)

    def step(self, action: NDArray[np.float32]) -> tuple[ObsArray, float, bool, bool, dict[str, Any]]:
        base = None
        if self.residual is not None:
            if self._obs is None:
                raise RuntimeError("SegwayTrainEnv.step before reset: call reset() first")
            base_action = self.residual.base_action(self._obs)
            base = float(base_action)
            action = self.residual.apply(base_action, action)
        obs, minus_cost_dt, terminated, truncated, info = self._inner.step(action)
        self._obs = obs
        if base is not None:
            info["base_action"] = base
        if self.reward == "exp":
            reward = math.exp(float(minus_cost_dt) / self.dt)  # exp(−c_k), c_k the cost rate per s
        else:
            reward = self.reward_scale * (self.alive_bonus * self.dt + float(minus_cost_dt))
        return obs, reward, terminated, truncated, info

    def render(self) -> Any:
        """The frame of the ``Segway-v0`` env that runs the episode (``render_mode`` as there)."""
        return self._base().render()

    def close(self) -> None:
        self._inner.close()
