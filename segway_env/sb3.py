"""Stable-Baselines3 ``VecEnv`` over :class:`~segway_env.vector.SegwayVectorEnv` (needs the ``train`` extra).

SB3 trains PPO, SAC and friends on a :class:`stable_baselines3.common.vec_env.VecEnv`; usually a
``DummyVecEnv`` of single envs, which steps them one by one in Python. :class:`SegwaySB3VecEnv`
instead steps every row in one batch and speaks SB3's protocol: same-step autoreset, the last
observation of a finished episode in ``info["terminal_observation"]`` and
``info["TimeLimit.truncated"]`` for episodes cut by the time limit. The rows are the episodes
of :class:`~segway_env.vector.SegwayVectorEnv` with same-step autoreset; ``seed(s)`` seeds its
one generator with ``s`` (see :mod:`segway_env.vector` for what that reproduces). Speed against
``DummyVecEnv``: ``BENCHMARKS.md`` (PPO and SAC, 8 and 64 envs).

This module imports stable-baselines3 at import time; ``import segway_env`` never imports it.

>>> from segway_env.sb3 import SegwaySB3VecEnv
>>> venv = SegwaySB3VecEnv("Segway-v0", num_envs=4)
>>> venv.seed(0)
[0, 1, 2, 3]
>>> venv.reset().shape
(4, 6)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from numpy.typing import NDArray

try:
    from stable_baselines3.common.vec_env import VecEnv
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        'segway_env.sb3 needs stable-baselines3; install it with: pip install "segway-gym[train]"'
    ) from exc

from segway_env.config import EnvConfig
from segway_env.vector import SegwayVectorEnv

__all__ = ["SegwaySB3VecEnv"]


class SegwaySB3VecEnv(VecEnv):
    """An SB3 ``VecEnv`` whose ``num_envs`` rows are one batched :class:`SegwayVectorEnv`.

    Parameters
    ----------
    env : str or SegwayVectorEnv
        A registered id (``"Segway-v0"``, ``"SegwayMeasured-v0"``), made with
        ``gym.make_vec(env, num_envs, autoreset_mode=SAME_STEP, **kwargs)`` so that the
        registration's kwargs and ``max_episode_steps`` apply; or an existing
        :class:`SegwayVectorEnv` built with ``autoreset_mode=AutoresetMode.SAME_STEP``.
    num_envs : int
        Number of rows (ignored, and must be left at its default, when ``env`` is a vector env).
    info_keys : iterable of str
        Keys of the env's ``info`` copied into every row's info dict each step (for example
        ``("rider_mass", "state", "force")``); none by default, since building ``num_envs``
        dicts of arrays per step costs more than the physics.
    **kwargs
        Keyword arguments of :class:`segway_env.SegwayEnv` (``rider_mass_range``, ``reference``, ...).

    Attributes
    ----------
    venv : SegwayVectorEnv
        The batched environment (its ``states``, ``rider_masses``, ...).
    last_info : dict
        The vector ``info`` of the last ``reset``/``step`` (Gymnasium's layout).
    """

    def __init__(
        self,
        env: str | SegwayVectorEnv = "Segway-v0",
        num_envs: int = 1,
        *,
        info_keys: Iterable[str] = (),
        **kwargs: Any,
    ) -> None:
        if isinstance(env, SegwayVectorEnv):
            if kwargs or num_envs != 1:
                raise ValueError(
                    "pass either a SegwayVectorEnv or an env id with num_envs and env kwargs, not both; "
                    f"got a SegwayVectorEnv with num_envs={num_envs} and kwargs {sorted(kwargs)}"
                )
            venv = env
        elif isinstance(env, str):
            made = gym.make_vec(
                env,
                num_envs=num_envs,
                vectorization_mode="vector_entry_point",
                autoreset_mode=AutoresetMode.SAME_STEP,
                **kwargs,
            )
            if not isinstance(made.unwrapped, SegwayVectorEnv):
                raise ValueError(
                    f"env id {env!r} is not served by SegwayVectorEnv (got {type(made.unwrapped).__name__})"
                )
            venv = made.unwrapped
        else:
            raise TypeError(f"env must be an env id or a SegwayVectorEnv, got {type(env).__name__}")
        if venv.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError(
                "SB3 needs same-step autoreset; build the vector env with "
                "SegwayVectorEnv(..., autoreset_mode=AutoresetMode.SAME_STEP)"
            )
        self.venv = venv
        self.info_keys = tuple(info_keys)
        unknown = set(self.info_keys) - {
            "time",
            "rider_mass",
            "reference",
            "reference_rate",
            "state",
            "force",
            "push",
            "cost",
        }
        if unknown:
            raise ValueError(
                f"info_keys has unknown keys {sorted(unknown)}; choose from time, rider_mass, reference, "
                "reference_rate, state, force, push, cost"
            )
        self.last_info: dict[str, Any] = {}
        self._actions: NDArray[np.float32] | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    # ------------------------------------------------------------------ VecEnv API
    def reset(self) -> NDArray[np.float32]:
        """Reset every row with the seed of :meth:`seed` and the options of :meth:`set_options` (then forget them).

        SB3's ``seed(s)`` gives row ``i`` the seed ``s + i``: here the rows share one generator,
        seeded ``s`` (batched episode starts); seeds set otherwise go to the rows one by one.
        """
        n = self.num_envs
        options = [dict(o) if o else None for o in self._options]
        seeds = list(self._seeds)
        if seeds[0] is not None and seeds == [seeds[0] + i for i in range(n)]:
            self.venv.seed_generator(seeds[0])  # SB3's seed(s): the shared generator, batched draws
            seeds = [None] * n
        obs, info = self.venv.reset_rows(np.arange(n), seeds, options)
        self.last_info = info
        self.reset_infos = self._row_infos(info, np.arange(n))
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: NDArray[np.float32]) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async(actions)")
        actions = np.asarray(self._actions, dtype=np.float32).reshape(self.num_envs, -1)
        self._actions = None
        obs, reward, terminated, truncated, info = self.venv.step(actions)
        self.last_info = info
        dones = terminated | truncated
        infos = self._row_infos(info, np.arange(self.num_envs))
        if dones.any():
            final_obs = info["final_obs"]
            final_infos = self._row_infos(info["final_info"], np.flatnonzero(dones))
            for j, i in enumerate(np.flatnonzero(dones).tolist()):
                infos[i] = final_infos[j]
                infos[i]["terminal_observation"] = final_obs[i]
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute of the (shared) env configuration, once per selected row."""
        value = getattr(self.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Rows share one configuration: setting an attribute requires selecting every row.

        The fields of :class:`~segway_env.config.EnvConfig` are frozen (the kernel's constants derive
        from them): build a new adapter with the keyword instead.
        """
        if len(list(self._get_indices(indices))) != self.num_envs:
            raise ValueError(
                f"the rows of SegwaySB3VecEnv share one configuration; set_attr({attr_name!r}) must address all rows"
            )
        if attr_name in {f.name for f in dataclasses.fields(EnvConfig)}:
            raise AttributeError(
                f"the env configuration is frozen: set_attr({attr_name!r}) cannot change it; build "
                f"SegwaySB3VecEnv(env_id, num_envs, {attr_name}=...) instead"
            )
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        """Call ``method_name`` of the vector env once and return its result for each selected row."""
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:  # type: ignore[type-arg]
        """No row is wrapped (wrap the whole VecEnv, e.g. in ``VecMonitor``, instead)."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[NDArray[np.uint8] | None]:
        """Rendering is not batched; render ``gym.make(env_id, render_mode="rgb_array")`` instead."""
        return [None for _ in range(self.num_envs)]

    # ------------------------------------------------------------------ internals
    def _row_infos(self, info: dict[str, Any], rows: NDArray[np.int64]) -> list[dict[str, Any]]:
        if not self.info_keys:
            return [{} for _ in range(len(rows))]
        out: list[dict[str, Any]] = []
        for i in rows.tolist():
            row: dict[str, Any] = {}
            for key in self.info_keys:
                value = info[key]
                row[key] = (
                    {k: float(v[i]) for k, v in value.items() if not k.startswith("_")} if key == "cost" else value[i]
                )
            out.append(row)
        return out
