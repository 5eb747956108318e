"""Shared machinery of the classical agents: argument checks, the nominal design model, shape handling.

Every classical agent follows SB3's split of a public ``predict`` (shapes, resets, clipping) over a
private ``_control`` (the maths on a batch), so the maths never sees a single observation.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import control
import numpy as np
from numpy.typing import NDArray

from segway_env import CostWeights, SegwayParams
from segway_env.dynamics import linearize

FloatArray = NDArray[np.float64]
State = tuple[NDArray[Any], ...]

#: Names of the observation components of ``Segway-v0`` and ``SegwayMeasured-v0``, in order.
STATE_OBS_NAMES = ("x", "x_dot", "theta", "theta_dot", "r", "r_dot")
MEASURED_OBS_NAMES = ("y_x", "y_theta", "r", "r_dot")
#: The names of each observation type's components (their count is the observation's length).
OBS_NAMES = {"state": STATE_OBS_NAMES, "measured": MEASURED_OBS_NAMES}
#: Default force scale of the registered envs, N (``a = F / max_force``).
DEFAULT_MAX_FORCE = 500.0


def check_positive(name: str, value: object, unit: str) -> float:
    """Return ``value`` as a float if it is a finite real number > 0, else raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number in {unit}, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be finite and > 0 {unit}, got {value!r}; pass a positive number")
    return v


def check_nonnegative(name: str, value: object, unit: str) -> float:
    """Return ``value`` as a float if it is a finite real number >= 0, else raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number in {unit}, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f"{name} must be finite and >= 0 {unit}, got {value!r}; pass 0 to disable it")
    return v


def check_force_limit(force_limit: object, max_force: float) -> float:
    """The actuator limit an agent plans or hedges against, N: ``max_force`` if ``None``, never above it."""
    return max_force if force_limit is None else min(check_positive("force_limit", force_limit, "N"), max_force)


def check_params(params: object) -> SegwayParams:
    """Return the nominal parameters (Table 1 if ``None``); anything but a :class:`SegwayParams` is an error."""
    if params is None:
        return SegwayParams()
    if not isinstance(params, SegwayParams):
        raise TypeError(
            f"params must be a segway_env.SegwayParams (the nominal design model), got {type(params).__name__}; "
            "e.g. params=SegwayParams(m=80.0)"
        )
    return params


def check_weights(weights: object) -> CostWeights:
    """Return the cost weights (the env's defaults if ``None``)."""
    if weights is None:
        return CostWeights()
    if not isinstance(weights, CostWeights):
        raise TypeError(f"weights must be a segway_env.CostWeights, got {type(weights).__name__}")
    return weights


def check_matrix(name: str, value: object, shape: tuple[int, int], *, symmetric: str = "") -> FloatArray:
    """Return ``value`` as a finite float array of ``shape``; ``symmetric`` in {"", "psd", "pd"} adds checks."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0 and shape == (1, 1):
        arr = arr.reshape(1, 1)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    if symmetric:
        if not np.allclose(arr, arr.T, atol=1e-12 * max(1.0, float(np.abs(arr).max()))):
            raise ValueError(f"{name} must be symmetric, got {arr.tolist()}")
        eig = np.linalg.eigvalsh(0.5 * (arr + arr.T))
        if symmetric == "pd" and eig.min() <= 0.0:
            raise ValueError(f"{name} must be positive definite, got eigenvalues {eig.tolist()}")
        if symmetric == "psd" and eig.min() < -1e-12 * max(1.0, float(abs(eig).max())):
            raise ValueError(f"{name} must be positive semidefinite, got eigenvalues {eig.tolist()}")
    return arr


def design_model(params: SegwayParams, dt: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Continuous ``(A, B)`` (corrected paper Eq. 12) and their exact ZOH discretisation ``(Ad, Bd)`` at ``dt`` s.

    ``B`` is for the force in N. The discretisation is exact for a piecewise-constant force, which is
    what the env applies over each control period.
    """
    A, B = linearize(params)
    sysd = control.c2d(control.ss(A, B, np.eye(4), np.zeros((4, 1))), dt, method="zoh")
    return A, B, np.asarray(sysd.A), np.asarray(sysd.B)


def require_stable(name: str, poles: NDArray[Any], *, discrete: bool) -> None:
    """Raise ``ValueError`` naming the design if any closed-loop pole is not strictly stable."""
    worst = float(np.max(np.abs(poles))) if discrete else float(np.max(np.real(poles)))
    if (discrete and worst >= 1.0) or (not discrete and worst >= 0.0):
        where = "|z| < 1" if discrete else "Re(s) < 0"
        raise ValueError(
            f"{name}: the nominal closed loop is not stable (needs every pole with {where}; poles "
            f"{np.round(poles, 5).tolist()}); choose other weights or gains"
        )


class ClassicalAgent(ABC):
    """Base of the classical agents: the SB3 ``PolicyPredictor`` protocol over a batched ``_control``.

    Subclasses set :attr:`env_id`, :attr:`name`, :attr:`obs_names`, implement :meth:`_control`,
    :meth:`_initial_state` (``None`` for a memoryless agent) and :meth:`as_statespace`.
    """

    #: Registered env id the agent is designed for.
    env_id: ClassVar[str] = "Segway-v0"
    #: Short display name.
    name: ClassVar[str] = "classical"
    #: Observation components, in the env's order; they name the inputs of :meth:`as_statespace`.
    obs_names: ClassVar[tuple[str, ...]] = STATE_OBS_NAMES

    def __init__(self, *, max_force: float, dt: float) -> None:
        self.max_force = check_positive("max_force", max_force, "N")
        self.dt = check_positive("dt", dt, "s")

    @property
    def obs_dim(self) -> int:
        """Length of one observation vector."""
        return len(self.obs_names)

    # ------------------------------------------------------------------ protocol
    def predict(
        self,
        observation: NDArray[Any] | dict[str, NDArray[Any]],
        state: State | None = None,
        episode_start: NDArray[Any] | None = None,
        deterministic: bool = False,
    ) -> tuple[NDArray[np.float32], State | None]:
        """Normalised action ``a`` in [-1, 1] for a batch of observations (SB3's ``PolicyPredictor``).

        Parameters
        ----------
        observation : ndarray, shape (n, obs_dim) or (obs_dim,)
            Observations of :attr:`env_id`, in the env's order (:attr:`obs_names`).
        state : tuple of ndarray or None
            The memory returned by the previous call; ``None`` starts every row afresh.
        episode_start : ndarray of bool, shape (n,), optional
            Rows whose episode starts with this observation; their memory is reset.
        deterministic : bool
            Ignored: classical agents are deterministic.

        Returns
        -------
        action : ndarray of float32, shape (n, 1), or (1,) for a single observation
            ``F / max_force``, clipped to [-1, 1].
        state : tuple of ndarray or None
            The memory for the next call (``None`` for memoryless agents).
        """
        del deterministic
        if isinstance(observation, dict):
            raise TypeError(f"{self.name}: observation must be an array, not a dict")
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        if single:
            obs = obs[None, :]
        if obs.ndim != 2 or obs.shape[1] != self.obs_dim:
            raise ValueError(
                f"{self.name}: observation must have shape (n, {self.obs_dim}) or ({self.obs_dim},) "
                f"{list(self.obs_names)} from {self.env_id}, got {np.shape(observation)}"
            )
        if not np.all(np.isfinite(obs)):
            raise ValueError(f"{self.name}: observation must be finite, got {obs.tolist()}")
        n = obs.shape[0]
        starts = self._check_episode_start(episode_start, n)
        fresh = self._initial_state(obs)
        if fresh is None:
            new_state = None
            action, _ = self._control(obs, None)
        else:
            if state is None:
                current = fresh
            else:
                current = self._check_state(state, fresh)
                if starts.any():
                    current = tuple(
                        np.where(starts.reshape((n,) + (1,) * (f.ndim - 1)), f, c)
                        for f, c in zip(fresh, current, strict=True)
                    )
            action, new_state = self._control(obs, current)
        out = np.clip(action, -1.0, 1.0).astype(np.float32).reshape(n, 1)
        return (out[0] if single else out), new_state

    def _check_episode_start(self, episode_start: NDArray[Any] | None, n: int) -> NDArray[np.bool_]:
        if episode_start is None:
            return np.zeros(n, dtype=bool)
        starts = np.asarray(episode_start).reshape(-1)
        if starts.shape != (n,):
            raise ValueError(
                f"{self.name}: episode_start must have one entry per observation row ({n}), got shape "
                f"{np.shape(episode_start)}"
            )
        return starts.astype(bool)

    def _check_state(self, state: object, fresh: State) -> State:
        if not isinstance(state, tuple) or len(state) != len(fresh):
            raise ValueError(
                f"{self.name}: state must be the tuple of {len(fresh)} arrays returned by the previous predict call "
                f"(or None for a fresh episode), got {type(state).__name__}"
            )
        checked = []
        for i, (s, f) in enumerate(zip(state, fresh, strict=True)):
            arr = np.asarray(s, dtype=np.float64)
            if arr.shape != f.shape:
                raise ValueError(
                    f"{self.name}: state[{i}] must have shape {f.shape} for this batch, got {arr.shape}; "
                    "pass state=None when the batch size changes"
                )
            checked.append(arr)
        return tuple(checked)

    # ------------------------------------------------------------------ to implement
    @abstractmethod
    def _initial_state(self, obs: FloatArray) -> State | None:
        """Fresh memory for every row of ``obs`` (n, obs_dim), or ``None`` for a memoryless agent."""

    @abstractmethod
    def _control(self, obs: FloatArray, state: State | None) -> tuple[FloatArray, State | None]:
        """Unclipped normalised action ``(n,)`` and the next memory, for a batch ``obs`` (n, obs_dim)."""

    @abstractmethod
    def as_statespace(self) -> control.StateSpace:
        """The (linear) controller from the observation vector to the normalised action ``a``."""

    def _statespace(self, A: NDArray[Any], B: NDArray[Any], C: NDArray[Any], D: NDArray[Any], dt: float) -> Any:
        """A named ``StateSpace`` with inputs :attr:`obs_names` and output ``a``."""
        nx = np.asarray(A).shape[0] if np.size(A) else 0
        return control.ss(
            A,
            B,
            C,
            D,
            dt,
            inputs=list(self.obs_names),
            outputs=["a"],
            states=[f"{self.name}_z{i}" for i in range(nx)],
            name=self.name,
        )

    def __repr__(self) -> str:
        return f"{type(self).__name__}(max_force={self.max_force}, dt={self.dt})"
