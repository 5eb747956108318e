"""The agent registry: names to factories, and how to evaluate one's own agent.

Every agent the evaluator scores satisfies SB3's ``PolicyPredictor`` protocol:
``predict(observation, state=None, episode_start=None, deterministic=False) -> (action, state)``
on batched observations ``(n_envs, obs_dim)``, actions ``(n_envs, 1)`` in ``[−1, 1]``. The
evaluator also reads, when present, ``name``, ``env_id`` (``"Segway-v0"`` or
``"SegwayMeasured-v0"``) and ``as_statespace()`` (the controller from observation to normalised
action, for the frequency analysis).

Registered names: the classical agents of :mod:`baselines` (``lqr``, ``lqr-ff``, ``mpc``,
``kalman-lqr``, ``kalman-lqr-white``, ``kalman-lqr-ff``, ``mrac``, ``pid``), the sanity probes of :mod:`baselines.sanity` (``balance-only``, ``zero-force``: they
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
- ``path/to/model.zip``: a self-contained model file (every ``segway-train`` model and checkpoint
  is one: :mod:`agents.bundle`), or one with its run folder's ``vecnormalize.pkl`` and
  ``run.json`` beside it; a bare SB3 file is refused with the ``python -m agents.bundle`` command
  that records whether it needs statistics. An optional prefix (``ppo:``, ``sac:``, ``td3:``,
  ``recurrentppo:``) must agree with the file;
- ``package.module:attribute`` (importable, or found in the current folder) or
  ``path/to/file.py:attribute``: a Python object with ``predict``, or a zero-argument factory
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
import importlib.util
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from agents.algorithms import ALGOS, PREFIXES
from baselines import OBS_NAMES
from baselines.protocol import Agent
from segway_env import ENV_IDS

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

#: The agent every score is normalised by: ``J(mrac) / J(agent)``.
REFERENCE_AGENT = "mrac"
#: An agent without ``env_id`` is placed by the length of its observation space.
_OBS_DIM_TO_ENV = {len(OBS_NAMES[observe]): env_id for env_id, observe in ENV_IDS.items()}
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


#: The white-noise model of ``kalman-lqr-white`` and ``kalman-lqr-ff``: std of the cart force and the push, N per sample.
_WHITE_NOISE: dict[str, float] = {"process_noise_std": 25.0, "push_noise_std": 50.0, "slope_noise_std": 0.0}

#: The kinds of board rows; :data:`UNSPECIFIED` marks an agent object that declares none.
KINDS: tuple[str, ...] = ("classical", "learned", "hybrid", "sanity")
UNSPECIFIED = "unspecified"
#: The built-in entries: name -> (factory, kind). Zoo entries take their kind from run.json (:func:`agent_kind`).
_BUILT_IN: dict[str, tuple[AgentFactory, str]] = {
    "lqr": (_baseline("LQRAgent"), "classical"),
    "lqr-ff": (_baseline("LQRFeedForwardAgent"), "classical"),
    "mpc": (_baseline("MPCAgent"), "classical"),
    "kalman-lqr": (_baseline("ObserverLQRAgent"), "classical"),
    # The filter without the terrain-force state (white cart-force and push noise only): cheaper on the
    # default scenarios, falls more often on rough-terrain; on the board so the trade-off is visible. Its
    # noise model (cart force 25 N, push 50 N per sample) was chosen on training seeds (docs/agents.md).
    # Its law on the estimate is the MPC's (the LQR where no constraint binds), as an engineer would ship it.
    "kalman-lqr-white": (_baseline("ObserverLQRAgent", "baselines", **_WHITE_NOISE, regulator="mpc"), "classical"),
    # The same filter and law with lqr-ff's ṙ feed-forward.
    "kalman-lqr-ff": (
        _baseline("ObserverLQRAgent", "baselines", **_WHITE_NOISE, feed_forward=True, regulator="mpc"),
        "classical",
    ),
    "mrac": (_baseline("MRACAgent"), "classical"),
    "pid": (_baseline("PIDAgent"), "classical"),
    "balance-only": (_baseline("BalanceOnlyAgent", "baselines.sanity"), "sanity"),
    "zero-force": (_baseline("ZeroForceAgent", "baselines.sanity"), "sanity"),
}
_REGISTRY: dict[str, AgentFactory] = {name: factory for name, (factory, _) in _BUILT_IN.items()}
_KIND: dict[str, str] = {name: kind for name, (_, kind) in _BUILT_IN.items()}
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


def _load_sb3(spec: str) -> Any:
    """A model file, self-contained (:mod:`agents.bundle`) or with its run folder's statistics beside it."""
    prefix, sep, path_str = spec.partition(":")
    if not sep or len(prefix) < 2:  # no prefix (a Windows drive letter is not one)
        prefix, path_str = "", spec
    elif prefix.lower() not in PREFIXES:
        raise ValueError(f"--agent {spec!r}: unknown algorithm prefix {prefix!r}; use one of {sorted(PREFIXES)}")
    path = Path(path_str)
    if not path.is_file():
        raise FileNotFoundError(f"SB3 model file {str(path)!r} does not exist; check the path passed to --agent")
    from agents.bundle import bundle_command, bundled_run, load_bundled
    from agents.sb3_agent import AgentLoadError, SB3Agent, model_algorithm, run_directory_of

    written_by = model_algorithm(path)  # also refuses a truncated or corrupt file, by name
    if prefix and written_by is not None and PREFIXES[prefix.lower()] != written_by:
        raise AgentLoadError(
            f"--agent {spec!r}: the prefix says {PREFIXES[prefix.lower()]!r}, but {path} was written by "
            f"{written_by!r}; drop the prefix or write {ALGOS[written_by].prefixes[0]}:{path}"
        )
    if bundled_run(path) is not None:  # self-contained: its own record and statistics
        return load_bundled(path, name=_file_label(path))
    if (run_dir := run_directory_of(path)) is not None:  # never score a model without its VecNormalize statistics
        return SB3Agent.load(run_dir)
    raise AgentLoadError(f"{path}: {bundle_command(path)}")


def _file_label(path: Path) -> str:
    """``runs/ppo/model.zip`` -> ``ppo`` (its folder, as a run folder is named), ``best.zip`` -> ``best``."""
    return path.resolve().parent.name if path.name == "model.zip" else path.stem


def _import(spec: str, module_name: str) -> Any:
    """A module by dotted name (from the installed packages or the current folder) or a ``.py`` file."""
    import sys

    if module_name.endswith(".py"):
        path = Path(module_name)
        if not path.is_file():
            raise ValueError(f"--agent {spec!r}: there is no file {module_name!r}")
        loader = importlib.util.spec_from_file_location(path.stem, path)
        if loader is None or loader.loader is None:
            raise ValueError(f"--agent {spec!r}: cannot load {module_name!r} as Python")
        module = importlib.util.module_from_spec(loader)
        sys.modules[path.stem] = module  # pickling (worker processes) finds the classes by module name
        loader.loader.exec_module(module)
        return module
    if "" not in sys.path and str(Path.cwd()) not in sys.path:  # console scripts leave the current folder out
        sys.path.append(str(Path.cwd()))
    try:
        return importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(
            f"--agent {spec!r}: cannot import module {module_name!r} ({exc}); run from the folder that holds it, "
            f"install its package, or name the file: path/to/{module_name.replace('.', '/')}.py:{spec.partition(':')[2]}"
        ) from exc


def _load_object(spec: str) -> Any:
    module_name, _, attr = spec.partition(":")
    module = _import(spec, module_name)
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
    if ":" in spec and (not spec.startswith((".", "/")) or spec.partition(":")[0].endswith(".py")):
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
