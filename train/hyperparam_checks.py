"""Type and range of every hyperparameter ``segway-train`` knows, checked before any env is built.

SB3 checks some of its arguments with ``assert`` (``batch_size=-5``), some only once training runs
(``batch_size=1.5``) and some never (``gamma=1.5`` trains silently). :func:`check_hyperparameter`
refuses each of these up front with a :class:`HyperparameterError` that names the parameter, the
constraint, the value and the fix. numpy scalars count as numbers; booleans are not numbers.

>>> check_hyperparameter("ppo", "gamma", 0.99)
0.99
>>> check_hyperparameter("ppo", "batch_size", 1.5)
Traceback (most recent call last):
...
train.hyperparam_checks.HyperparameterTypeError: batch_size must be an integer >= 2, got 1.5 (float); fix it in the config or with --hyperparams batch_size=...
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from agents.algorithms import on_policy

__all__ = [
    "HyperparameterError",
    "HyperparameterTypeError",
    "as_integer",
    "as_real",
    "check_hyperparameter",
    "check_normalize_kwargs",
]


class HyperparameterError(ValueError):
    """A hyperparameter is out of its range, or a combination of them is inconsistent."""


class HyperparameterTypeError(HyperparameterError, TypeError):
    """A hyperparameter has the wrong type (catch it as ``TypeError`` or as :class:`HyperparameterError`)."""


def _fix(name: str) -> str:
    return f"fix it in the config or with --hyperparams {name}=..."


def as_integer(value: Any) -> int | None:
    """``value`` as an int if it is an integer, else ``None``.

    numpy integers and integral floats (YAML's ``!!float 3e5``) count; booleans do not: ``True`` as
    a batch size is a mistake, not 1.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    if isinstance(value, numbers.Integral):
        return int(value)
    f = float(value)
    return int(f) if math.isfinite(f) and f.is_integer() else None


def as_real(value: Any) -> float | None:
    """``value`` as a finite float if it is a real number (numpy scalars included, booleans not), else ``None``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    f = float(value)
    return f if math.isfinite(f) else None


@dataclass(frozen=True)
class _Rule:
    kind: str  # "int", "real", "bool"
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    special: tuple[Any, ...] = ()  # values accepted as they are (None, -1, "auto", ...)
    text: str = ""  # the constraint in words

    def describe(self) -> str:
        if self.text:
            return self.text
        noun = {"int": "an integer", "real": "a number", "bool": "true or false"}[self.kind]
        if self.low is not None and self.high is not None:
            bounds = f" in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}]"
        elif self.low is not None:
            bounds = f" {'>' if self.low_open else '>='} {self.low:g}"
        else:
            bounds = ""
        extra = "".join(f" or {s!r}" for s in self.special)
        return f"{noun}{bounds}{extra}"


def _int(low: int, text: str = "", special: tuple[Any, ...] = ()) -> _Rule:
    return _Rule("int", low, special=special, text=text)


def _real(low: float, high: float | None = None, low_open: bool = False, special: tuple[Any, ...] = ()) -> _Rule:
    return _Rule("real", low, high, low_open, special)


_SCHEDULE_TEXT = "a number > 0 or 'lin_<number>' (a linear schedule)"
#: Every hyperparameter with a known type and range; a key not listed is passed to SB3 as it is.
_RULES: dict[str, _Rule] = {
    "learning_rate": _Rule("real", 0.0, low_open=True, text=_SCHEDULE_TEXT),
    "clip_range": _Rule("real", 0.0, low_open=True, text=_SCHEDULE_TEXT),
    "clip_range_vf": _real(0.0, low_open=True, special=(None,)),
    "n_steps": _int(1),
    "n_epochs": _int(1),
    "gamma": _real(0.0, 1.0, low_open=True),
    "gae_lambda": _real(0.0, 1.0),
    "vf_coef": _real(0.0),
    "max_grad_norm": _real(0.0, low_open=True),
    "target_kl": _real(0.0, low_open=True, special=(None,)),
    "normalize_advantage": _Rule("bool"),
    "use_sde": _Rule("bool"),
    "use_sde_at_warmup": _Rule("bool"),
    "optimize_memory_usage": _Rule("bool"),
    "sde_sample_freq": _int(1, special=(-1,)),
    "buffer_size": _int(1),
    "learning_starts": _int(0),
    "tau": _real(0.0, 1.0, low_open=True),
    "gradient_steps": _int(1, special=(-1,)),
    "target_update_interval": _int(1),
    "policy_delay": _int(1),
    "target_policy_noise": _real(0.0),
    "target_noise_clip": _real(0.0),
    "stats_window_size": _int(1),
}


def _rule(algo: str, name: str) -> _Rule | None:
    if name == "batch_size":  # PPO normalises advantages over a minibatch: SB3 asserts batch_size > 1
        return _int(2) if on_policy(algo) else _int(1)
    if name == "ent_coef":
        if on_policy(algo):
            return _real(0.0)
        return _Rule("real", 0.0, text="a number >= 0, 'auto' or 'auto_<initial value>'")
    if name == "train_freq":
        return _Rule("int", 1, text="an integer >= 1 or [integer >= 1, 'step' | 'episode']")
    return _RULES.get(name)


def _bad(name: str, rule: _Rule, value: Any, wrong_type: bool) -> HyperparameterError:
    cls = HyperparameterTypeError if wrong_type else HyperparameterError
    shown = f"{value!r} ({type(value).__name__})" if wrong_type else repr(value)
    return cls(f"{name} must be {rule.describe()}, got {shown}; {_fix(name)}")


def _check_special_forms(name: str, value: Any, rule: _Rule) -> tuple[bool, Any]:
    """Values that are not plain numbers but valid: schedules, 'auto' entropy, train_freq tuples."""
    if name in ("learning_rate", "clip_range") and (isinstance(value, str) or callable(value)):
        return True, value  # 'lin_<x>' strings are parsed (and checked) by train.config._schedule
    if name == "ent_coef" and isinstance(value, str):
        head, _, tail = value.partition("_")
        if head == "auto" and (not tail or (as_real(_to_float(tail)) or 0.0) > 0.0):
            return True, value
        raise _bad(name, rule, value, wrong_type=False)
    if name == "train_freq" and isinstance(value, (list, tuple)):
        if len(value) == 2 and (as_integer(value[0]) or 0) >= 1 and value[1] in ("step", "episode"):
            return True, (int(value[0]), value[1])
        raise _bad(name, rule, value, wrong_type=False)
    return False, value


def _to_float(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def check_hyperparameter(algo: str, name: str, value: Any) -> Any:
    """``value`` of the hyperparameter ``name`` of ``algo``, checked (numpy scalars become Python numbers)."""
    rule = _rule(algo, name)
    if rule is None:
        return value
    if any(value is s or (type(value) is type(s) and value == s) for s in rule.special):
        return value
    handled, result = _check_special_forms(name, value, rule)
    if handled:
        return result
    if rule.kind == "bool":
        if isinstance(value, bool) or type(value).__name__ == "bool_":
            return bool(value)
        raise _bad(name, rule, value, wrong_type=True)
    number: float | int | None = as_integer(value) if rule.kind == "int" else as_real(value)
    if number is None:
        non_finite = isinstance(value, numbers.Real) and not isinstance(value, bool) and not math.isfinite(float(value))
        raise _bad(name, rule, value, wrong_type=not non_finite)
    low_ok = rule.low is None or (number > rule.low if rule.low_open else number >= rule.low)
    if not (low_ok and (rule.high is None or number <= rule.high)):
        raise _bad(name, rule, value, wrong_type=False)
    return number


#: Keyword arguments of SB3's ``VecNormalize`` that a config may set, with their checks.
_NORMALIZE_KEYS: dict[str, Callable[[Any], bool]] = {
    "norm_obs": lambda v: isinstance(v, bool),
    "norm_reward": lambda v: isinstance(v, bool),
    "clip_obs": lambda v: (as_real(v) or 0.0) > 0.0,
    "clip_reward": lambda v: (as_real(v) or 0.0) > 0.0,
    "gamma": lambda v: 0.0 < (as_real(v) or 0.0) <= 1.0,
    "epsilon": lambda v: (as_real(v) or 0.0) > 0.0,
}
_NORMALIZE_TEXT = {
    "norm_obs": "true or false",
    "norm_reward": "true or false",
    "clip_obs": "a number > 0",
    "clip_reward": "a number > 0",
    "gamma": "a number in (0, 1]",
    "epsilon": "a number > 0",
}


def check_normalize_kwargs(kwargs: Any) -> dict[str, Any]:
    """The ``normalize_kwargs`` of a config, checked key by key against ``VecNormalize``'s arguments."""
    if not isinstance(kwargs, dict):
        raise HyperparameterTypeError(
            f"normalize_kwargs must be a mapping such as {{gamma: 0.999}}, got {kwargs!r}; fix it in the config"
        )
    out: dict[str, Any] = {}
    for key, value in kwargs.items():
        if key not in _NORMALIZE_KEYS:
            raise HyperparameterError(
                f"normalize_kwargs has the unknown key {key!r}; VecNormalize takes {sorted(_NORMALIZE_KEYS)}"
            )
        if not _NORMALIZE_KEYS[key](value):
            raise HyperparameterError(
                f"normalize_kwargs.{key} must be {_NORMALIZE_TEXT[key]}, got {value!r}; fix it in the config"
            )
        out[key] = value if isinstance(value, bool) else float(value)
    return out
