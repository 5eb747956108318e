r"""Sanity probes of the leaderboard: agents that must *not* score well, by construction.

They are not contenders. A benchmark of tracking must rank a controller that ignores the
reference far below one that follows it, and a controller that does nothing below everything:

- :class:`BalanceOnlyAgent` keeps the rider upright and the cart near ``x = 0`` with the LQR's
  own state-feedback gain (:class:`baselines.LQRAgent`, imported, not re-derived), ``a = −K s /
  max_force``, and gives the reference ``r`` and its rate ``ṙ`` a weight of zero. It is as good a
  regulator as the LQR (identical on scenarios that hold ``r = 0``) and does no tracking at all;
  ``tests/eval/test_sanity.py`` asserts it scores at most 0.5 against MRAC on every scenario whose
  reference moves.
- :class:`ZeroForceAgent` always commands zero force: the upright is unstable (pole at +7.6 rad/s),
  so the rider falls within about a second of every episode and the board must rank it last.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from baselines._common import DEFAULT_MAX_FORCE, STATE_OBS_NAMES, ClassicalAgent, FloatArray, State
from baselines.lqr import LQRAgent
from segway_env import DT, SegwayParams

__all__ = ["BalanceOnlyAgent", "ZeroForceAgent"]


class BalanceOnlyAgent(ClassicalAgent):
    """Balances with the LQR's state-feedback gain ``K`` and ignores ``r`` and ``ṙ`` (sanity reference).

    Parameters
    ----------
    params : SegwayParams, optional
        Nominal design model of the LQR whose gain is used.
    max_force, dt : float
        As for :class:`baselines.LQRAgent`.

    Examples
    --------
    >>> agent = BalanceOnlyAgent()
    >>> a0, _ = agent.predict(np.zeros(6, dtype=np.float32))
    >>> a1, _ = agent.predict(np.array([0, 0, 0, 0, 5.0, 2.0], dtype=np.float32))
    >>> bool(a0[0] == a1[0] == 0.0)
    True
    """

    env_id: ClassVar[str] = "Segway-v0"
    name: ClassVar[str] = "balance-only"
    obs_names: ClassVar[tuple[str, ...]] = STATE_OBS_NAMES

    def __init__(
        self, *, params: SegwayParams | None = None, max_force: float = DEFAULT_MAX_FORCE, dt: float = DT
    ) -> None:
        super().__init__(max_force=max_force, dt=dt)
        self.lqr = LQRAgent(params=params, max_force=max_force, dt=dt)
        #: Action per observation component; the ``r`` and ``ṙ`` entries are zero.
        self.gain: FloatArray = np.zeros((1, 6))
        self.gain[0, :4] = -np.asarray(self.lqr.K, dtype=np.float64).reshape(4) / self.max_force

    def _initial_state(self, obs: FloatArray) -> State | None:
        return None

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        return obs @ self.gain[0], None

    def as_statespace(self) -> Any:
        """The static discrete controller ``a = −K s / max_force`` at ``dt`` (zero columns for ``r``, ``ṙ``)."""
        return self._statespace(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((1, 0)), self.gain, self.dt)


class ZeroForceAgent(ClassicalAgent):
    """Commands zero force whatever it observes: falls in every episode (sanity probe, must rank last).

    >>> a, _ = ZeroForceAgent().predict(np.ones((3, 6), dtype=np.float32))
    >>> a.ravel().tolist()
    [0.0, 0.0, 0.0]
    """

    env_id: ClassVar[str] = "Segway-v0"
    name: ClassVar[str] = "zero-force"
    obs_names: ClassVar[tuple[str, ...]] = STATE_OBS_NAMES

    def __init__(self, *, max_force: float = DEFAULT_MAX_FORCE, dt: float = DT) -> None:
        super().__init__(max_force=max_force, dt=dt)

    def _initial_state(self, obs: FloatArray) -> State | None:
        return None

    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        return np.zeros(obs.shape[0]), None

    def as_statespace(self) -> Any:
        """The zero controller (static, discrete at ``dt``)."""
        return self._statespace(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((1, 0)), np.zeros((1, 6)), self.dt)
