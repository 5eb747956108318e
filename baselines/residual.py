r"""The classical base law of a *residual* (hybrid) policy: ``a = clip(a_base(o) + s · a_policy, −1, 1)``.

A residual policy learns a correction on top of a classical law instead of the whole action: at
initialisation (``a_policy ≈ 0``) it *is* that law, and training only has to find where the law
is wrong. The base law here is ``lqr-ff`` (:class:`baselines.lqr.LQRFeedForwardAgent`, the LQR on
the full tracking error with ``ṙ`` fed forward, nominal design), written on the ``-v1``
error-coordinate observation ``o = [x − r, ẋ − ṙ, θ, θ̇, ṙ, x]`` (:func:`segway_env.formulation.v1_features`)
that the residual policy itself observes:

.. math::

    a_\text{base}(o) = -K\,[o_0, o_1, o_2, o_3]^T / F_\text{max},

which is exactly ``LQRFeedForwardAgent.predict`` on the ``Segway-v0`` observation the ``-v1`` one
was mapped from (``-K E [x, ẋ, θ, θ̇, r, ṙ]`` with ``E`` the tracking-error map), before its clip.
The applied normalised action (force ``a · F_max``, N) is the clip of the sum: a residual scale
``s`` bounds how far the policy can move the base (``s = 1``: anywhere in [−1, 1]).

The training task applies it in the env (``gym.make("SegwayTrain-v0", residual="lqr-ff",
residual_scale=s)``, :mod:`segway_env.train_task`), a loaded model's agent in ``predict``
(:class:`agents.sb3_agent.SB3Agent` with ``residual``); both read the same :class:`ResidualLaw`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from baselines.lqr import LQRFeedForwardAgent

__all__ = ["RESIDUAL_LAWS", "ResidualLaw", "residual_law"]

#: The classical laws a residual policy can sit on, by their board names.
RESIDUAL_LAWS: tuple[str, ...] = ("lqr-ff",)


@dataclass(frozen=True)
class ResidualLaw:
    """``clip(a_base(o) + scale · a_policy, −1, 1)`` on ``-v1`` state observations (module docstring).

    Parameters
    ----------
    law : str
        The base law's board name, one of :data:`RESIDUAL_LAWS`.
    scale : float
        ``s`` in ``(0, 1]``: the policy's action (in [−1, 1]) moves the base by at most ``s``
        (normalised force, i.e. ``s · F_max`` N).
    """

    law: str = "lqr-ff"
    scale: float = 1.0
    #: Base action per ``-v1`` observation component, shape (6,): ``a_base = gain @ o``.
    gain: NDArray[np.float64] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.law not in RESIDUAL_LAWS:
            raise ValueError(f"residual must be one of {RESIDUAL_LAWS}, got {self.law!r}; e.g. residual='lqr-ff'")
        scale = self.scale
        if not (
            isinstance(scale, (int, float)) and not isinstance(scale, bool) and math.isfinite(scale) and 0 < scale <= 1
        ):
            raise ValueError(f"residual_scale must be a number in (0, 1], got {scale!r}; e.g. residual_scale=0.5")
        object.__setattr__(self, "scale", float(scale))
        base = LQRFeedForwardAgent()
        gain = np.zeros(6)
        gain[:4] = -base.K[0] / base.max_force  # on [x − r, ẋ − ṙ, θ, θ̇]; nothing on ṙ or x
        object.__setattr__(self, "gain", gain)

    def base_action(self, observation: NDArray[Any]) -> NDArray[np.float64]:
        """The base law's normalised action, unclipped, for ``-v1`` observations of shape ``(..., 6)``."""
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape[-1:] != (6,):
            raise ValueError(
                f"a residual on {self.law} needs Segway-v1 state observations [x-r, xd-rd, th, thd, rd, x] "
                f"(6 entries), got shape {obs.shape}"
            )
        return np.asarray(obs @ self.gain)

    def combine(self, observation: NDArray[Any], policy_action: NDArray[Any]) -> NDArray[np.float32]:
        """``clip(a_base(o) + scale · a_policy, −1, 1)``: ``(n, 1)`` for ``(n, 6)`` observations, ``(1,)`` for one."""
        return self.apply(self.base_action(observation), policy_action)

    def apply(self, base: NDArray[np.float64], policy_action: NDArray[Any]) -> NDArray[np.float32]:
        """:meth:`combine` from the base action ``base`` (:meth:`base_action`) already computed.

        The policy's action is clipped to its space ``[−1, 1]`` first, as the env would clip it.
        """
        policy = np.clip(np.asarray(policy_action, dtype=np.float64).reshape(base.shape), -1.0, 1.0)
        return np.clip(base + self.scale * policy, -1.0, 1.0).astype(np.float32)[..., None]

    def to_dict(self) -> dict[str, Any]:
        """What ``run.json`` records (``{"law": ..., "scale": ...}``), read back by :func:`residual_law`."""
        return {"law": self.law, "scale": self.scale}


def residual_law(record: Any) -> ResidualLaw | None:
    """The :class:`ResidualLaw` of a ``run.json`` ``"residual"`` record (``None`` for ``None``)."""
    if record is None:
        return None
    if not (isinstance(record, dict) and set(record) <= {"law", "scale"} and "law" in record):
        raise ValueError(
            f'a residual record must be {{"law": name, "scale": s}}, got {record!r}; e.g. {{"law": "lqr-ff", "scale": 0.5}}'
        )
    return ResidualLaw(str(record["law"]), record.get("scale", 1.0))
