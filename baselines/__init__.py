"""Classical reference agents of segway-gym and the :class:`Agent` protocol they share with learned agents.

Every agent is designed on the nominal parameters (``segway_env.SegwayParams()``) and never reads
the sampled rider mass; each also gives its linear controller as a ``control.StateSpace``
(``as_statespace()``) from its observation vector to the normalised action.

>>> import gymnasium as gym
>>> import segway_env
>>> from baselines import LQRAgent
>>> agent = LQRAgent()
>>> env = gym.make(agent.env_id)
>>> obs, info = env.reset(seed=0)
>>> action, state = agent.predict(obs)
>>> action.shape, state
((1,), None)
"""

from __future__ import annotations

from baselines._common import MEASURED_OBS_NAMES, OBS_NAMES, STATE_OBS_NAMES
from baselines.linear import closed_loop, linear_plant
from baselines.lqr import LQRAgent, LQRFeedForwardAgent, OracleLQRAgent
from baselines.mpc import MPCAgent
from baselines.mrac import MRACAgent
from baselines.observer import ObserverLQRAgent
from baselines.pid import PIDAgent
from baselines.protocol import Agent
from baselines.rollout import Episode, rollout, step_metrics

__all__ = [
    "MEASURED_OBS_NAMES",
    "OBS_NAMES",
    "STATE_OBS_NAMES",
    "Agent",
    "Episode",
    "LQRAgent",
    "LQRFeedForwardAgent",
    "MPCAgent",
    "MRACAgent",
    "ObserverLQRAgent",
    "OracleLQRAgent",
    "PIDAgent",
    "closed_loop",
    "linear_plant",
    "rollout",
    "step_metrics",
]
