"""rl-zoo3 compatibility: ``python -m rl_zoo3.train --gym-packages segway_env --conf-file train/hyperparams/rl_zoo3/<algo>.yml``.

rl-zoo3 is in the ``dev`` extra, so ``make test`` (and CI) runs these; with ``CI`` set a missing
rl-zoo3 is a failure, elsewhere a skip.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

# Only look rl-zoo3 up, never import it here: importing it patches Gymnasium's TimeLimit for the whole
# test process (rl_zoo3.gym_patches adds info["TimeLimit.truncated"]), which other tests would see.
if importlib.util.find_spec("rl_zoo3") is None:
    if os.environ.get("CI"):  # CI installs it (the dev extra): a missing client must fail, not skip
        raise ImportError('rl-zoo3 is missing: make install, or pip install "segway-gym[zoo]"')
    pytest.skip('needs rl-zoo3: pip install "segway-gym[zoo]"', allow_module_level=True)

from train.config import HYPERPARAMS_DIR

ZOO_CONF = HYPERPARAMS_DIR / "rl_zoo3"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("algo", "env_id", "tiny"),
    [
        ("ppo", "Segway-v0", ["n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1"]),
        ("sac", "SegwayMeasured-v0", ["learning_starts:50", "batch_size:32", "buffer_size:1000"]),
    ],
)
def test_rl_zoo3_trains_from_our_conf_file(algo: str, env_id: str, tiny: list[str], tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", env_id, "--gym-packages", "segway_env",
           "--conf-file", str(ZOO_CONF / f"{algo}.yml"), "-n", "200", "--eval-freq", "-1",
           "--log-folder", str(tmp_path), "-tb", "", "--hyperparams", *tiny]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    (run,) = (tmp_path / algo).iterdir()
    assert (run / f"{env_id}.zip").is_file(), done.stdout[-2000:]
    assert (run / env_id / "vecnormalize.pkl").is_file()  # our configs normalise observations
    from agents.sb3_agent import AgentLoadError
    from eval.registry import resolve_agent

    with pytest.raises(AgentLoadError, match=r"normalisation statistics beside it \(vecnormalize\.pkl\)"):
        resolve_agent(str(run / f"{env_id}.zip"))  # segway-eval never scores it without them


def _as_rl_zoo3(entry: dict[str, Any]) -> dict[str, Any]:
    """Our entry in rl-zoo3's format: what the rl_zoo3/ files must say (differences of format only)."""
    out = dict(entry)
    for key in ("eval_freq", "checkpoint_freq"):  # rl-zoo3's --eval-freq / --save-freq
        out.pop(key, None)
    if out.pop("normalize", False):
        out["normalize"] = out.pop("normalize_kwargs", {}) or True
    history = out.pop("history", 0)
    if history:
        out["env_wrapper"] = [{"segway_env.history.HistoryObservation": {"k": history}}]
    kwargs = dict(out.get("policy_kwargs", {}))
    if kwargs.get("activation_fn") == "tanh":  # SB3's default for PPO; rl-zoo3 would need a Python string
        del kwargs["activation_fn"]
    if kwargs:
        out["policy_kwargs"] = kwargs
    return out


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_rl_zoo3_files_say_what_our_files_say(algo: str) -> None:
    ours = yaml.safe_load((HYPERPARAMS_DIR / f"{algo}.yml").read_text())
    theirs = yaml.safe_load((ZOO_CONF / f"{algo}.yml").read_text())
    assert theirs, f"{ZOO_CONF / algo}.yml is empty"
    for env_id, entry in theirs.items():
        assert entry == _as_rl_zoo3(ours[env_id]), f"{algo}.yml and rl_zoo3/{algo}.yml differ for {env_id}"
