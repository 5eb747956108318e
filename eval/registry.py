"""The agent registry: names to factories, and how to evaluate one's own agent.

Every agent the evaluator scores satisfies SB3's ``PolicyPredictor`` protocol:
``predict(observation, state=None, episode_start=None, deterministic=False) -> (action, state)``
on batched observations ``(n_envs, obs_dim)``, actions ``(n_envs, 1)`` in ``[−1, 1]``. The
evaluator also reads, when present, ``name``, ``env_id`` (``"Segway-v0"`` or
``"SegwayMeasured-v0"``) and ``as_statespace()`` (the controller from observation to normalised
action, for the frequency analysis).

Registered names: the classical agents of :mod:`baselines` (``lqr``, ``lqr-ff``, ``mpc``,
``kalman-lqr``, ``mrac``, ``pid``), the sanity probes of :mod:`baselines.sanity` (``balance-only``, ``zero-force``: they
must score low, see :data:`SANITY_AGENTS`), then every entry shipped in the zoo (``agents/zoo/<name>/``, loaded with
:func:`agents.zoo.load_zoo_agent`), then the ``segway_gym.agents`` entry-point group (each entry
point loads a zero-argument factory); :func:`register_agent` adds more at run time.

Evaluating your own agent
-------------------------
:func:`resolve_agent` (and so ``segway-eval --agent …`` and ``segway-leaderboard --agent …``)
accepts, besides a registered name:

- an object with ``predict`` (Python API: ``evaluate(my_agent, "step")``);
- a run directory (``segway-train --out`` folder or zoo entry with ``model.zip``, ``run.json`` and
  ``vecnormalize.pkl``): loaded with :meth:`agents.sb3_agent.SB3Agent.load`, normalisation included;
- ``path/to/model.zip``: a bare stable-baselines3 model, loaded with the algorithm named by a prefix
  ``ppo:path.zip`` (``a2c``, ``ddpg``, ``ppo``, ``sac``, ``td3``, ``recurrentppo``, ``tqc``, ``trpo``)
  or, without one, with each of those in turn; its env id follows from its observation space
  (6 → ``Segway-v0``, 4 → ``SegwayMeasured-v0``). Models trained under ``VecNormalize`` must be
  wrapped by the user (a ``predict`` that normalises with the saved statistics);
- ``package.module:attribute``: a Python object with ``predict``, or a zero-argument factory
  returning one.

Kinds
-----
Every row of the board has a kind (:data:`KINDS`): ``classical`` (a designed control law),
``learned`` (trained from data), ``hybrid`` (a learned policy on top of a classical law) or
``sanity`` (a probe, never a contender). :func:`agent_kind` reads it from one place per source:
the table :data:`_KIND` beside the built-in entries below, a zoo entry's ``run.json`` (its
``"kind"``, else ``learned``: every zoo entry is trained), the agent's own ``kind`` attribute for
objects and entry points, ``learned`` for an SB3 model file or run directory, and
:data:`UNSPECIFIED` for an object that declares none.
"""

from __future__ import annotations

import difflib
import importlib
import importlib.metadata
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from baselines.protocol import Agent

__all__ = [
    "ENV_IDS",
    "KINDS",
    "REFERENCE_AGENT",
    "SANITY_AGENTS",
    "UNSPECIFIED",
    "Agent",
    "agent_env_id",
    "agent_kind",
    "agent_name",
    "agent_names",
    "make_agent",
    "register_agent",
    "resolve_agent",
]

#: The env ids an agent may declare, and the observation type each stands for.
ENV_IDS: dict[str, str] = {"Segway-v0": "state", "SegwayMeasured-v0": "measured"}
#: The agent every score is normalised by: ``J(mrac) / J(agent)``.
REFERENCE_AGENT = "mrac"
_OBS_DIM_TO_ENV = {6: "Segway-v0", 4: "SegwayMeasured-v0"}
_SB3_ALGOS = ("ppo", "sac", "td3", "a2c", "ddpg", "recurrentppo", "tqc", "trpo")
ENTRY_POINT_GROUP = "segway_gym.agents"


AgentFactory = Callable[[], Any]


def _baseline(class_name: str, module_name: str = "baselines", **kwargs: Any) -> AgentFactory:
    def factory() -> Any:
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:  # pragma: no cover - the package ships with the distribution
            raise ImportError(
                f"the classical agents live in the 'baselines' package, which failed to import ({exc}); "
                'reinstall with pip install -e ".[dev]"'
            ) from exc
        return getattr(module, class_name)(**kwargs)

    args = ", ".join(f"{k}={v!r}" for k, v in kwargs.items())
    factory.__name__ = f"make_{class_name}"
    factory.__doc__ = f"``{module_name}.{class_name}({args})``" + (
        "" if kwargs else " with its default (nominal) design."
    )
    return factory


_REGISTRY: dict[str, AgentFactory] = {
    "lqr": _baseline("LQRAgent"),
    "lqr-ff": _baseline("LQRFeedForwardAgent"),
    "mpc": _baseline("MPCAgent"),
    "kalman-lqr": _baseline("ObserverLQRAgent"),
    # The filter without the terrain-force state (white cart-force and push noise only): cheaper on the
    # default scenarios, falls more often on rough-terrain; on the board so the trade-off is visible.
    "kalman-lqr-white": _baseline("ObserverLQRAgent", process_noise_std=100.0, slope_noise_std=0.0),
    "mrac": _baseline("MRACAgent"),
    "pid": _baseline("PIDAgent"),
    "balance-only": _baseline("BalanceOnlyAgent", "baselines.sanity"),
    "zero-force": _baseline("ZeroForceAgent", "baselines.sanity"),
}
#: The kinds of board rows; :data:`UNSPECIFIED` marks an agent object that declares none.
KINDS: tuple[str, ...] = ("classical", "learned", "hybrid", "sanity")
UNSPECIFIED = "unspecified"
#: The kind of each built-in entry (zoo entries: their run.json, :func:`agent_kind`).
_KIND: dict[str, str] = {
    "lqr": "classical",
    "lqr-ff": "classical",
    "mpc": "classical",
    "kalman-lqr": "classical",
    "kalman-lqr-white": "classical",
    "mrac": "classical",
    "pid": "classical",
    "balance-only": "sanity",
    "zero-force": "sanity",
}
#: Registered sanity probes (:mod:`baselines.sanity`): shown on the board, marked, never contenders.
SANITY_AGENTS: tuple[str, ...] = tuple(n for n, k in _KIND.items() if k == "sanity")
_entry_points_loaded = False


def _zoo_factory(name: str) -> AgentFactory:
    def factory() -> Any:
        from agents.zoo import load_zoo_agent

        return load_zoo_agent(name)

    factory.__name__ = f"load_zoo_{name}"
    return factory


def _load_entry_points() -> None:
    """Add the zoo's shipped entries and the ``segway_gym.agents`` entry points (once, lazily)."""
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    try:
        from agents.zoo import zoo_names
    except ImportError:  # the zoo needs the train extra (stable-baselines3); without it, no learned agents
        names: list[str] = []
    else:
        names = zoo_names()
    for name in names:
        _REGISTRY.setdefault(name, _zoo_factory(name))
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        _REGISTRY.setdefault(ep.name, ep.load)


def register_agent(name: str, factory: AgentFactory, *, overwrite: bool = False, kind: str | None = None) -> None:
    """Register ``factory`` (zero arguments, returns an agent) under ``name``, of ``kind`` (:data:`KINDS`) if given.

    >>> register_agent("lqr", lambda: None)
    Traceback (most recent call last):
    ...
    ValueError: agent name 'lqr' is already registered; pass overwrite=True to replace it
    """
    if not isinstance(name, str) or not name or any(c.isspace() for c in name) or ":" in name:
        raise ValueError(f"agent name must be a non-empty string without spaces or ':', got {name!r}")
    if not callable(factory):
        raise TypeError(f"factory must be callable with no arguments, got {type(factory).__name__}")
    if name in _REGISTRY and not overwrite:
        raise ValueError(f"agent name {name!r} is already registered; pass overwrite=True to replace it")
    _REGISTRY[name] = factory
    _KIND.pop(name, None)
    if kind is not None:
        _KIND[name] = _check_kind(kind, f"register_agent({name!r}, kind=...)")


def _check_kind(kind: object, source: str) -> str:
    if kind not in KINDS:
        raise ValueError(f"{source}: kind must be one of {list(KINDS)}, got {kind!r}")
    return str(kind)


def agent_kind(spec: Any, agent: Any) -> str:
    """The kind (:data:`KINDS`) of the agent built from ``spec`` by :func:`resolve_agent`.

    A built-in name: its entry in the registry's kind table; a zoo entry: ``"kind"`` of its
    ``run.json``, else ``learned``; otherwise the agent's ``kind`` attribute, else ``learned`` for
    an SB3 model file or run directory and :data:`UNSPECIFIED` for any other object.

    >>> agent_kind("lqr", None), agent_kind("zero-force", None)
    ('classical', 'sanity')
    """
    if isinstance(spec, str) and spec in _KIND:
        return _KIND[spec]
    declared = getattr(agent, "kind", None)
    if declared is not None:
        return _check_kind(declared, f"agent {agent_name(agent)!r}")
    if isinstance(spec, str):
        run_json = _zoo_run_json(spec) if spec in _REGISTRY else None
        if run_json is not None:
            kind = json.loads(run_json.read_text()).get("kind", "learned")
            return _check_kind(kind, str(run_json))
        if spec.endswith(".zip") or Path(spec).is_dir():
            return "learned"
    return UNSPECIFIED


def _zoo_run_json(name: str) -> Path | None:
    try:
        from agents.zoo import ZOO_DIR
    except ImportError:  # no train extra: no zoo
        return None
    path = ZOO_DIR / name / "run.json"
    return path if path.is_file() else None


def agent_names() -> tuple[str, ...]:
    """The registered agent names (classical first, then learned ones in registration order)."""
    _load_entry_points()
    return tuple(_REGISTRY)


def _unknown(name: str) -> ValueError:
    names = agent_names()
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.5)
    hint = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    return ValueError(
        f"unknown agent {name!r}.{hint} Registered agents: {', '.join(names)}. "
        "You can also pass an SB3 model file (path/to/model.zip, optionally 'ppo:path/to/model.zip') "
        "or 'package.module:attribute' naming an object with predict()."
    )


def make_agent(name: str) -> Any:
    """Build the registered agent ``name``; an unknown name raises ``ValueError`` with "Did you mean …?"."""
    if not isinstance(name, str):
        raise TypeError(f"agent name must be a str, got {type(name).__name__}")
    _load_entry_points()
    if name not in _REGISTRY:
        raise _unknown(name)
    return _check_agent(_REGISTRY[name](), name)


def _check_agent(agent: Any, source: str) -> Any:
    if not callable(getattr(agent, "predict", None)):
        raise TypeError(
            f"{source!r} did not give an agent: {type(agent).__name__} has no predict(observation, state, "
            "episode_start, deterministic) method"
        )
    return agent


def _sb3_agent(model: Any, name: str) -> Any:
    """A bare SB3 model as an :class:`agents.SB3Agent` (raw observations); env id from its observation size."""
    from agents.sb3_agent import SB3Agent

    shape = getattr(model.observation_space, "shape", None)
    dim = shape[0] if shape and len(shape) == 1 else None
    if dim not in _OBS_DIM_TO_ENV:
        raise ValueError(
            f"SB3 model {name!r} observes shape {shape}; the Segway envs observe (6,) (Segway-v0) "
            "or (4,) (SegwayMeasured-v0)"
        )
    return SB3Agent(model, _OBS_DIM_TO_ENV[dim], None, name=name)


def _load_sb3(spec: str) -> Any:
    algo, sep, path_str = spec.partition(":")
    if not sep or algo.lower() not in _SB3_ALGOS:
        algo, path_str = "", spec
    path = Path(path_str)
    if not path.is_file():
        raise FileNotFoundError(f"SB3 model file {str(path)!r} does not exist; check the path passed to --agent")
    from agents.sb3_agent import SB3Agent, run_directory_of

    if (run_dir := run_directory_of(path)) is not None:  # never score a model without its VecNormalize statistics
        return SB3Agent.load(run_dir)
    try:
        import sb3_contrib
        import stable_baselines3
    except ImportError as exc:
        raise ImportError(f'loading {path} needs stable-baselines3: pip install "segway-gym[train]" ({exc})') from exc
    classes: dict[str, Any] = {
        "ppo": stable_baselines3.PPO,
        "sac": stable_baselines3.SAC,
        "td3": stable_baselines3.TD3,
        "a2c": stable_baselines3.A2C,
        "ddpg": stable_baselines3.DDPG,
        "recurrentppo": sb3_contrib.RecurrentPPO,
        "tqc": sb3_contrib.TQC,
        "trpo": sb3_contrib.TRPO,
    }
    tried = [algo.lower()] if algo else list(_SB3_ALGOS)
    errors = []
    for key in tried:
        try:
            model = classes[key].load(path, device="cpu")
        except Exception as exc:  # a wrong algorithm class fails in many ways; try the next one
            errors.append(f"{key}: {type(exc).__name__}: {exc}"[:200])
            continue
        return _sb3_agent(model, path.stem)
    raise ValueError(
        f"could not load {path} as any of {tried}; prefix the algorithm, e.g. 'sac:{path}'. " + "; ".join(errors)
    )


def _load_object(spec: str) -> Any:
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"--agent {spec!r}: cannot import module {module_name!r} ({exc})") from exc
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ValueError(f"--agent {spec!r}: module {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if isinstance(obj, type) or (not callable(getattr(obj, "predict", None)) and callable(obj)):
        obj = obj()  # a class or a factory: build the agent with its defaults
    return obj


def resolve_agent(spec: Any) -> Any:
    """An agent from a registered name, an SB3 ``.zip`` path, ``module:attribute`` or an object with ``predict``."""
    if not isinstance(spec, str):
        return _check_agent(spec, type(spec).__name__)
    _load_entry_points()
    if spec in _REGISTRY:
        return make_agent(spec)
    if spec.endswith(".zip"):
        return _check_agent(_load_sb3(spec), spec)
    if Path(spec).is_dir():
        from agents.sb3_agent import SB3Agent

        return _check_agent(SB3Agent.load(spec), spec)
    if ":" in spec and not spec.startswith((".", "/")):
        return _check_agent(_load_object(spec), spec)
    raise _unknown(spec)


def agent_name(agent: Any) -> str:
    """The agent's ``name`` attribute, else its class name."""
    name = getattr(agent, "name", None)
    return str(name) if name else type(agent).__name__


def agent_env_id(agent: Any) -> str:
    """The env id an agent runs on: its ``env_id``, else inferred from an SB3-style ``observation_space``."""
    env_id = getattr(agent, "env_id", None)
    if env_id is None:
        shape = getattr(getattr(agent, "observation_space", None), "shape", None)
        if shape and len(shape) == 1 and shape[0] in _OBS_DIM_TO_ENV:
            return _OBS_DIM_TO_ENV[shape[0]]
        raise ValueError(
            f"agent {agent_name(agent)!r} declares no env_id; set agent.env_id to one of {list(ENV_IDS)} "
            "(Segway-v0 observes [x, ẋ, θ, θ̇, r, ṙ], SegwayMeasured-v0 observes [x, θ, r, ṙ])"
        )
    if env_id not in ENV_IDS:
        raise ValueError(f"agent {agent_name(agent)!r} has env_id={env_id!r}; expected one of {list(ENV_IDS)}")
    return str(env_id)
