"""Typed training configuration read from rl-zoo3-style YAML (``yaml.safe_load``).

A file ``train/hyperparams/<algo>.yml`` maps env ids to entries such as::

    Segway-v0:
      n_timesteps: !!float 1e6
      n_envs: 8
      normalize: true
      policy: MlpPolicy
      policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}
      learning_rate: lin_3e-4      # rl-zoo3's linear schedule
      n_steps: 512

The keys of :class:`TrainConfig` are read as such; every other key is an argument of the
algorithm's constructor and is checked against its signature, so a misspelt key is an error
("Did you mean …?"), never silently ignored.
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from agents.algorithms import ALGORITHMS, algorithm_class, on_policy
from train.hyperparam_checks import (
    HyperparameterError,
    HyperparameterTypeError,
    as_integer,
    check_hyperparameter,
    check_normalize_kwargs,
)

__all__ = ["ACTIVATIONS", "HYPERPARAMS_DIR", "TrainConfig", "load_config", "parse_overrides", "resolve_hyperparams"]

HYPERPARAMS_DIR = Path(__file__).with_name("hyperparams")
#: ``policy_kwargs.activation_fn`` names and the ``torch.nn`` module each stands for.
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}
_SCHEDULED = ("learning_rate", "clip_range")
#: Integer fields of :class:`TrainConfig`: name, smallest value, meaning.
_COUNTS = (
    ("n_timesteps", 1, "environment steps"),
    ("n_envs", 1, "parallel envs"),
    ("history", 0, "steps of observation history"),
    ("eval_freq", 0, "environment steps"),
    ("checkpoint_freq", 0, "environment steps"),
)


def _did_you_mean(word: str, options: list[str]) -> str:
    close = difflib.get_close_matches(word, options, n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


@dataclass(frozen=True)
class TrainConfig:
    """One training run's configuration.

    Attributes
    ----------
    algo : str
        One of ``ppo``, ``sac``, ``td3``, ``recurrent_ppo``.
    env_id : str
        ``Segway-v0`` or ``SegwayMeasured-v0``.
    n_timesteps : int
        Total environment steps.
    n_envs : int
        Parallel envs (``DummyVecEnv``: one process, ``torch.set_num_threads(1)``).
    policy : str
        SB3 policy name (``MlpPolicy``, ``MlpLstmPolicy``).
    normalize : bool
        Wrap the envs in ``VecNormalize``; its statistics are saved with the model.
    normalize_kwargs : dict
        Arguments of ``VecNormalize`` (e.g. ``norm_reward``, ``clip_obs``, ``gamma``).
    env_kwargs : dict
        Keyword arguments of ``gym.make(env_id, ...)``.
    policy_kwargs : dict
        ``net_arch``, ``activation_fn`` (a name: tanh, relu, elu, leaky_relu), ``log_std_init``, ...
    hyperparams : dict
        Remaining constructor arguments of the algorithm, validated against its signature.
    history : int
        If > 0, the policy sees the last ``history`` observations and actions
        (:class:`segway_env.history.HistoryObservation`): a history-based agent.
    eval_freq : int
        Environment steps between evaluations with the shared evaluator (0: none).
    checkpoint_freq : int
        Environment steps between checkpoints.
    """

    algo: str
    env_id: str
    n_timesteps: int
    n_envs: int = 1
    policy: str = "MlpPolicy"
    normalize: bool = False
    normalize_kwargs: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparams: dict[str, Any] = field(default_factory=dict)
    history: int = 0
    eval_freq: int = 0
    checkpoint_freq: int = 50_000

    def __post_init__(self) -> None:
        if self.algo not in ALGORITHMS:
            raise ValueError(
                f"algo must be one of {ALGORITHMS}, got {self.algo!r}{_did_you_mean(self.algo, list(ALGORITHMS))}"
            )
        for name, low, what in _COUNTS:
            value = getattr(self, name)
            number = as_integer(value)
            if number is None or number < low:
                cls = HyperparameterTypeError if number is None else HyperparameterError
                raise cls(
                    f"{name} must be an integer >= {low}, got {value!r} (it counts {what}); fix it in the config or on the command line"
                )
            object.__setattr__(self, name, number)  # numpy integers and 1e6-style floats become ints
        if not isinstance(self.normalize, bool):
            raise HyperparameterTypeError(
                f"normalize must be true or false, got {self.normalize!r}; fix it in the config"
            )
        object.__setattr__(self, "normalize_kwargs", check_normalize_kwargs(self.normalize_kwargs))
        if self.normalize_kwargs and not self.normalize:
            raise HyperparameterError(
                "normalize_kwargs is set but normalize is false; set normalize: true or drop them"
            )
        for name in ("env_kwargs", "policy_kwargs", "hyperparams"):
            if not isinstance(getattr(self, name), dict):
                raise HyperparameterTypeError(f"{name} must be a mapping, got {getattr(self, name)!r}; fix the config")
        act = self.policy_kwargs.get("activation_fn")
        if act is not None and act not in ACTIVATIONS:
            raise ValueError(f"policy_kwargs.activation_fn must be one of {tuple(ACTIVATIONS)}, got {act!r}")
        resolve_hyperparams(self.algo, self.hyperparams)  # validates names, types, ranges and schedules
        batch, steps = self.hyperparams.get("batch_size"), self.hyperparams.get("n_steps")
        if on_policy(self.algo) and batch is not None and steps is not None:
            if int(batch) > int(steps) * self.n_envs:
                raise HyperparameterError(
                    f"batch_size ({batch}) must be <= n_steps x n_envs ({steps} x {self.n_envs}), the rollout it is "
                    "drawn from; fix it: lower batch_size or raise n_steps"
                )

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (what ``config.yaml`` of a run holds)."""
        return dataclasses.asdict(self)

    def with_overrides(self, **changes: Any) -> TrainConfig:
        """A copy with top-level fields or algorithm hyperparameters replaced (validated again)."""
        own = {f.name for f in dataclasses.fields(self)}
        top = {k: v for k, v in changes.items() if k in own}
        hyper = {**self.hyperparams, **{k: v for k, v in changes.items() if k not in own}}
        return dataclasses.replace(self, **top, hyperparams=hyper)


def _schedule(value: Any, name: str) -> Any:
    """rl-zoo3's ``lin_<x>``: a linear schedule from ``x`` to 0 over training."""
    if isinstance(value, str):
        if not value.startswith("lin_"):
            raise ValueError(f"{name} must be a number or 'lin_<number>', got {value!r}")
        try:
            start = float(value[4:])
        except ValueError as exc:
            raise ValueError(f"{name} must be a number or 'lin_<number>', got {value!r}") from exc
        if not (math.isfinite(start) and start > 0):
            raise ValueError(f"{name}: the schedule's start must be > 0, got {value!r}")
        return _LinearSchedule(start)
    return value


@dataclass(frozen=True)
class _LinearSchedule:
    start: float

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.start


def resolve_hyperparams(algo: str, hyperparams: Mapping[str, Any]) -> dict[str, Any]:
    """Check ``hyperparams`` against the algorithm's constructor and turn ``lin_x`` into schedules."""
    cls = algorithm_class(algo)
    allowed = [p for p in inspect.signature(cls.__init__).parameters if p not in ("self", "policy", "env")]
    reserved = {"policy_kwargs", "seed", "tensorboard_log", "verbose", "device"}
    out: dict[str, Any] = {}
    for key, value in hyperparams.items():
        if key in reserved:
            raise ValueError(f"hyperparameter {key!r} is set by segway-train itself; remove it from the config")
        if key not in allowed:
            raise ValueError(
                f"unknown hyperparameter {key!r} for {algo}{_did_you_mean(key, allowed + [f.name for f in dataclasses.fields(TrainConfig)])}"
            )
        value = check_hyperparameter(algo, key, value)
        out[key] = _schedule(value, key) if key in _SCHEDULED else value
    return out


def load_config(
    algo: str, env_id: str, path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
) -> TrainConfig:
    """The entry for ``env_id`` in ``train/hyperparams/<algo>.yml`` (or the YAML file ``path``).

    ``overrides`` (``--timesteps``, ``--hyperparams``, ...) replace the entry's keys before the
    configuration is built and checked, so they may supply a key the file lacks.
    """
    file = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    if not file.is_file():
        raise FileNotFoundError(
            f"no hyperparameter file {file}; algorithms with one: {sorted(p.stem for p in HYPERPARAMS_DIR.glob('*.yml'))}"
        )
    try:
        data = yaml.safe_load(file.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f", line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise HyperparameterError(f"{file}{where}: not valid YAML ({problem}); fix the file there") from exc
    if not isinstance(data, dict) or env_id not in data:
        known = sorted(data) if isinstance(data, dict) else []
        raise ValueError(f"{file} has no entry for env id {env_id!r}; entries: {known}{_did_you_mean(env_id, known)}")
    if not isinstance(data[env_id], dict):
        raise HyperparameterError(
            f"{file}: the entry {env_id!r} must be a mapping of hyperparameters, got {data[env_id]!r}"
        )
    entry = {**data[env_id], **(overrides or {})}
    own = {f.name for f in dataclasses.fields(TrainConfig)} - {"algo", "env_id", "hyperparams"}
    top = {k: entry.pop(k) for k in list(entry) if k in own}
    if "n_timesteps" not in top:
        raise HyperparameterError(
            f"{file}: the entry {env_id!r} has no n_timesteps; add 'n_timesteps: !!float 1e6' there or pass --timesteps"
        )
    return TrainConfig(algo=algo, env_id=env_id, hyperparams=entry, **top)


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """``["learning_rate=1e-3", "n_steps=256"]`` → a dict, each value read with ``yaml.safe_load``."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--hyperparams takes key=value pairs, got {item!r}")
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise ValueError(
                f"--hyperparams {item!r}: the value is not valid YAML ({problem}); check the brackets and "
                f"quote the whole pair for the shell, e.g. 'policy_kwargs={{net_arch: [64, 64]}}'"
            ) from exc
        if isinstance(value, str):
            try:
                value = float(value) if any(c in value for c in ".e") and not value.startswith("lin_") else value
            except ValueError:
                pass
        out[key] = value
    return out
