"""segway-gym: a Gymnasium benchmark of a Segway with a human rider (rider on a cart, paper §2).

Importing the package registers ``Segway-v0`` (full state) and ``SegwayMeasured-v0`` (noisy
position and tilt only, paper Eq. 13), and their learnable formulation ``Segway-v1`` /
``SegwayMeasured-v1`` (error coordinates, scaled reward, training references:
:mod:`segway_env.formulation`), and the learned agents' training task ``SegwayTrain-v0``
(:mod:`segway_env.train_task`).
"""

from __future__ import annotations

import warnings

from gymnasium.envs.registration import register, registry

from segway_env.cost import CostWeights
from segway_env.disturbances import MassStep, Push, RandomPushes
from segway_env.env import SegwayEnv
from segway_env.params import MassRange, SegwayParams
from segway_env.references import (
    MixtureReference,
    Reference,
    SineReference,
    SquareReference,
    StepReference,
)

__version__ = "0.1.0"

#: Control period of the registered envs, s, and the episode length in steps (10 s).
DT = 0.01
MAX_EPISODE_STEPS = 1000

__all__ = [
    "DT",
    "ENV_IDS",
    "MAX_EPISODE_STEPS",
    "CostWeights",
    "MassRange",
    "MassStep",
    "MixtureReference",
    "Push",
    "RandomPushes",
    "Reference",
    "SegwayEnv",
    "SegwayParams",
    "SineReference",
    "SquareReference",
    "StepReference",
    "__version__",
]

#: The benchmark's env ids and the observation each gives (``"state"`` or ``"measured"``).
ENV_IDS = {"Segway-v0": "state", "SegwayMeasured-v0": "measured"}
for _id, _observe in ENV_IDS.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point="segway_env.env:SegwayEnv",
            vector_entry_point="segway_env.vector:SegwayVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs={"observe": _observe, "dt": DT},
        )

# The pymunk rigid-body backends; pymunk itself is imported only when one is made.
# ``*Measured-v0`` observe as ``SegwayMeasured-v0``; RIGID_IDS maps each Lagrangian id to its twin.
_RIGID_ENTRY_POINTS = {
    "SegwayRigid-v0": ("segway_env.rigid:SegwayRigidEnv", "state"),
    "SegwayRigidMeasured-v0": ("segway_env.rigid:SegwayRigidEnv", "measured"),
    "SegwayWheeled-v0": ("segway_env.wheeled:SegwayWheeledEnv", "state"),
    "SegwayWheeledMeasured-v0": ("segway_env.wheeled:SegwayWheeledEnv", "measured"),
}
RIGID_IDS = {"Segway-v0": "SegwayRigid-v0", "SegwayMeasured-v0": "SegwayRigidMeasured-v0"}
WHEELED_IDS = {"Segway-v0": "SegwayWheeled-v0", "SegwayMeasured-v0": "SegwayWheeledMeasured-v0"}
for _id, (_entry_point, _observe) in _RIGID_ENTRY_POINTS.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point=_entry_point,
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs={"observe": _observe, "dt": DT},
        )

# The learnable formulation: wrappers over the -v0 env, segway_env/formulation.py.
for _id, _observe in (("Segway-v1", "state"), ("SegwayMeasured-v1", "measured")):
    if _id not in registry:
        register(
            id=_id,
            entry_point="segway_env.formulation:make_segway_v1",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs={"observe": _observe, "dt": DT},
        )

# The training task of the learned agents: the alive-bonus reward whose return is
# const − J, segway_env/train_task.py. Its own name, not a -v1 of Segway: Gymnasium would call
# Segway-v0 "out of date" on every make.
if "SegwayTrain-v0" not in registry:
    register(
        id="SegwayTrain-v0",
        entry_point="segway_env.train_task:SegwayTrainEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
        kwargs={"observe": "state", "dt": DT},
    )

# Gymnasium warns on every gym.make of an id whose newer version exists ("Segway-v0 is out of
# date"); -v0 is the benchmark's scored formulation, not a deprecated one, so that warning is muted.
warnings.filterwarnings("ignore", message=r".*Segway\w*-v0 is out of date")
