"""Check an agent against the evaluator's protocol before a board run: ``segway-eval --check SPEC``.

:func:`check_agent` builds the agent (any ``--agent`` form: a registered name, a run folder, a
model file, ``module:factory`` or ``file.py:factory``, or the object itself) and runs it the way
:mod:`eval.runner` does, on observations of its own env (seeds from ``CHECK_SEED``, disjoint from
the board's), then reports each check as ``ok``, ``warn`` or ``FAIL`` with the reason:

- ``build``: it resolves to an object with ``predict``;
- ``env_id``: it declares ``Segway-v0`` or ``SegwayMeasured-v0`` (or an SB3 observation space);
- ``call``: ``predict(obs, state=None, episode_start=ones, deterministic=True)`` returns ``(action, state)``;
- ``shape``: actions are ``(n, 1)`` for ``(n, obs_dim)`` observations, also for ``n = 1``
  (``(n,)`` is accepted by the evaluator, with a warning);
- ``values``: actions are finite floats in ``[-1, 1]`` (the evaluator clips to ``[-1, 1]``);
- ``deterministic``: the same inputs give the same actions;
- ``episode_start``: after ``CHECK_STEPS`` periods with its state carried, ``episode_start=True``
  gives the actions of a fresh start (the state of a finished episode must not leak into the next);
- ``batch``: each row's action does not depend on the other rows (the board stacks every episode);
- ``closed loop``: ``CHECK_STEPS`` periods in the env run with finite actions;
- ``speed``: the time per batched call and what it costs a board that makes one call per control
  period of each default scenario (at most; a warning above :data:`SLOW_BOARD_S`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["CHECK_SEED", "CHECK_STEPS", "SLOW_BOARD_S", "Check", "CheckReport", "check_agent"]

#: Seed of the checker's episodes (disjoint from the board's seeds).
CHECK_SEED = 1_000_000
#: Control periods the checker runs with the state carried.
CHECK_STEPS = 100
#: Seconds of ``predict`` calls in a default board above which the speed check warns.
SLOW_BOARD_S = 600.0
_BATCH = 6


@dataclass(frozen=True)
class Check:
    """One check: its name, ``ok`` / ``warn`` / ``FAIL``, and what was found."""

    name: str
    status: str
    detail: str


@dataclass
class CheckReport:
    """Every check of one agent; :attr:`ok` if none failed."""

    agent: str
    checks: list[Check] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return all(c.status != "FAIL" for c in self.checks)

    def text(self) -> str:
        """The report as printed by ``segway-eval --check``."""
        width = max(len(c.name) for c in self.checks)
        lines = [f"checking {self.agent}"]
        lines += [f"  {c.status:<4}  {c.name:<{width}}  {c.detail}" for c in self.checks]
        verdict = "ready for the board" if self.ok else "not ready: fix the FAIL lines"
        return "\n".join([*lines, f"{self.agent}: {verdict}"])


class _Failed(Exception):
    """A check failed in a way the later checks depend on."""

    def __init__(self, name: str, detail: str) -> None:
        super().__init__(detail)
        self.name = name


def _call(agent: Any, obs: Any, state: Any, start: Any) -> tuple[np.ndarray[Any, Any], Any]:
    out = agent.predict(obs, state=state, episode_start=start, deterministic=True)
    if not (isinstance(out, tuple) and len(out) == 2):
        raise _Failed("call", f"predict must return the pair (action, state), got {type(out).__name__}")
    return np.asarray(out[0]), out[1]


def check_agent(spec: Any) -> CheckReport:
    """Run every check on ``spec`` (see the module docstring); never raises for a faulty agent."""
    import gymnasium as gym

    import segway_env  # noqa: F401 - registers the ids
    from eval.registry import agent_env_id, agent_name, resolve_agent

    report = CheckReport(spec if isinstance(spec, str) else type(spec).__name__)

    def add(name: str, status: str, detail: str) -> None:
        report.checks.append(Check(name, status, detail))

    try:
        agent = resolve_agent(spec)
        report.agent = agent_name(agent) if not isinstance(spec, str) else spec
        add("build", "ok", f"{type(agent).__name__} named {agent_name(agent)!r}")
        env_id = agent_env_id(agent)
        add("env_id", "ok", env_id)
    except Exception as exc:  # the user's code may raise anything; the report names it
        add("build" if not report.checks else "env_id", "FAIL", f"{type(exc).__name__}: {exc}")
        return report
    envs = gym.make_vec(env_id, num_envs=_BATCH, vectorization_mode="vector_entry_point")
    try:
        _run_checks(agent, envs, add)
    except _Failed as exc:
        add(exc.name, "FAIL", str(exc))
    except Exception as exc:
        add("call", "FAIL", f"predict raised {type(exc).__name__}: {exc}")
    finally:
        envs.close()
    return report


def _run_checks(agent: Any, envs: Any, add: Any) -> None:
    obs, _ = envs.reset(seed=CHECK_SEED)
    starts = np.ones(_BATCH, dtype=bool)
    first, _ = _call(agent, obs, None, starts)
    add("call", "ok", f"predict({obs.shape}) returned an array of shape {first.shape}, dtype {first.dtype}")
    one, _ = _call(agent, obs[:1], None, starts[:1])
    if first.shape == (_BATCH, 1) and one.shape == (1, 1):
        add("shape", "ok", "(n, 1) for n observations, also for n = 1")
    elif first.shape == (_BATCH,) and one.shape == (1,):
        add("shape", "warn", "(n,) actions: the evaluator reshapes them, SB3's protocol is (n, 1)")
    else:
        raise _Failed(
            "shape", f"actions must be (n, 1): got {first.shape} for {_BATCH} observations and {one.shape} for 1"
        )
    action = first.reshape(_BATCH)
    if not np.issubdtype(first.dtype, np.floating) or not np.all(np.isfinite(action)):
        add("values", "FAIL", f"actions must be finite floats, got {action} ({first.dtype})")
    elif np.any(np.abs(action) > 1.0):
        add("values", "warn", f"actions outside [-1, 1] ({action.min():.3g} .. {action.max():.3g}) are clipped")
    else:
        add("values", "ok", f"finite, in [{action.min():.3g}, {action.max():.3g}]")
    again, _ = _call(agent, obs, None, starts)
    same = np.allclose(again.reshape(_BATCH), action, atol=1e-6, equal_nan=True)
    differ = f"deterministic=True gave {again.reshape(_BATCH)} after {action}: the board must score one policy"
    add("deterministic", "ok" if same else "FAIL", "same inputs, same actions" if same else differ)
    rows = np.concatenate([_call(agent, obs[i : i + 1], None, starts[:1])[0].reshape(1) for i in range(_BATCH)])
    independent = np.allclose(rows, action, atol=1e-5, equal_nan=True)
    shared = f"row by row {rows} but batched {action}: rows must not share state or statistics"
    add("batch", "ok" if independent else "FAIL", "each row's action is its own" if independent else shared)
    state, current, elapsed, falls = None, obs, 0.0, 0
    start = starts
    for _ in range(CHECK_STEPS):
        began = time.perf_counter()
        act, state = _call(agent, current, state, start)
        elapsed += time.perf_counter() - began
        act = act.reshape(_BATCH, 1).astype(np.float32)
        if not np.all(np.isfinite(act)):
            raise _Failed("closed loop", f"non-finite actions {act.ravel()} in closed loop")
        current, _, terminated, truncated, _ = envs.step(np.clip(act, -1.0, 1.0))
        falls += int(np.sum(terminated))
        start = np.logical_or(terminated, truncated)
    add("closed loop", "ok", f"{CHECK_STEPS} periods x {_BATCH} episodes, finite actions ({falls} falls)")
    fresh, _ = _call(agent, obs, state, starts)
    resets = np.allclose(fresh.reshape(_BATCH), action, atol=1e-5, equal_nan=True)
    leaks = (
        "with the state of a finished episode and episode_start=True it acted differently from a fresh start: "
        "reset the state where episode_start is true"
    )
    add("episode_start", "ok" if resets else "FAIL", "episode_start=True restarts the state" if resets else leaks)
    import segway_env
    from eval.scenarios import DEFAULT_SCENARIOS, get_scenario

    per_call = elapsed / CHECK_STEPS
    board = per_call * sum(round(get_scenario(n).duration / segway_env.DT) for n in DEFAULT_SCENARIOS)
    note = f" (> {SLOW_BOARD_S:g} s: make predict faster)" if board > SLOW_BOARD_S else ""
    detail = f"{per_call * 1e3:.2f} ms per batched call, about {board:.0f} s of calls in a default board{note}"
    add("speed", "warn" if note else "ok", detail)
