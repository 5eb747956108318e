"""The learning algorithms a run may name: one table, as rl-zoo3's ``ALGOS``, read by every module.

``segway-train --algo``, ``run.json``'s ``"algo"``, ``segway-sweep --algos``, the hyperparameter
checks and the ``segway-eval --agent ALGO:model.zip`` prefixes all come from :data:`ALGOS`. Each
entry names its class lazily (``module``, ``cls``): stable-baselines3 and sb3-contrib are the
``train`` extra, imported only when a model is built or loaded (:func:`algorithm_class`).

>>> ALGORITHMS
('ppo', 'sac', 'td3', 'recurrent_ppo', 'ars')
>>> PREFIXES["recurrentppo"]
'recurrent_ppo'
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

__all__ = ["ALGORITHMS", "ALGOS", "POLICY_MODULES", "PREFIXES", "Algorithm", "algorithm_class", "on_policy"]


@dataclass(frozen=True)
class Algorithm:
    """One learning algorithm: where its class lives and how the other tables refer to it."""

    #: The module and the class name of the SB3 / sb3-contrib algorithm.
    module: str
    cls: str
    #: The module of the policy class a model file of this algorithm stores (``None``: not recognised from a file).
    policy_module: str | None
    #: ``segway-eval --agent PREFIX:model.zip`` prefixes naming it (none: not accepted as a prefix).
    prefixes: tuple[str, ...]
    #: On-policy with a rollout of ``n_steps`` per env (PPO's family): minibatches are drawn from that rollout.
    on_policy: bool = False


ALGOS: dict[str, Algorithm] = {
    "ppo": Algorithm("stable_baselines3", "PPO", "stable_baselines3.common.policies", ("ppo",), on_policy=True),
    "sac": Algorithm("stable_baselines3", "SAC", "stable_baselines3.sac.policies", ("sac",)),
    "td3": Algorithm("stable_baselines3", "TD3", "stable_baselines3.td3.policies", ("td3",)),
    "recurrent_ppo": Algorithm(
        "sb3_contrib", "RecurrentPPO", "sb3_contrib.common.recurrent.policies", ("recurrentppo", "recurrent_ppo"), True
    ),
    # augmented random search of sb3-contrib (e.g. with its LinearPolicy); train.ars is this project's own
    "ars": Algorithm("sb3_contrib", "ARS", None, ()),
}

#: Algorithm names accepted in ``run.json`` and by ``segway-train --algo``.
ALGORITHMS = tuple(ALGOS)
#: The algorithm that writes a model file, by the module of the policy class the file stores.
#: PPO's ``ActorCriticPolicy`` is also A2C's: a file is checked against its run, not identified alone.
POLICY_MODULES = {a.policy_module: name for name, a in ALGOS.items() if a.policy_module is not None}
#: ``segway-eval --agent PREFIX:model.zip`` prefixes and the algorithm each names.
PREFIXES = {prefix: name for name, a in ALGOS.items() for prefix in a.prefixes}


def on_policy(algo: str) -> bool:
    """Whether ``algo`` is one of :data:`ALGOS` and on-policy (PPO's family); ``False`` for an unknown name."""
    return algo in ALGOS and ALGOS[algo].on_policy


def algorithm_class(algo: str) -> Any:
    """The SB3 / sb3-contrib class for ``algo`` (imported lazily: needs the ``train`` extra)."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGORITHMS}, got {algo!r}")
    entry = ALGOS[algo]
    try:
        module = importlib.import_module(entry.module)
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ImportError('learned agents need the train extra: pip install "segway-gym[train]"') from exc
    return getattr(module, entry.cls)
