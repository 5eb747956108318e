"""agents.algorithms: the one algorithm table names real classes, and every reader agrees with it."""

from __future__ import annotations

import doctest

import pytest

import agents.algorithms
from agents.algorithms import ALGORITHMS, ALGOS, POLICY_MODULES, PREFIXES, algorithm_class, on_policy


def test_docstring_examples() -> None:
    result = doctest.testmod(agents.algorithms)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_every_entry_names_its_class_and_the_policy_module_its_files_store(algo: str) -> None:
    cls = algorithm_class(algo)
    assert cls.__name__ == ALGOS[algo].cls
    module = ALGOS[algo].policy_module
    if module is not None:  # the default policy's class lives in the module a model file records
        policy = next(iter(cls.policy_aliases.values()))
        assert policy.__module__ == module and POLICY_MODULES[module] == algo


def test_prefixes_and_the_on_policy_family() -> None:
    assert PREFIXES == {
        "ppo": "ppo",
        "sac": "sac",
        "td3": "td3",
        "recurrentppo": "recurrent_ppo",
        "recurrent_ppo": "recurrent_ppo",
    }
    assert [a for a in ALGORITHMS if on_policy(a)] == ["ppo", "recurrent_ppo"]
    assert not on_policy("a2c")  # an unknown name is no member of the family


def test_an_unknown_algorithm_is_named() -> None:
    with pytest.raises(ValueError, match=r"algo must be one of .*'ppo'.*got 'ppo2'"):
        algorithm_class("ppo2")
