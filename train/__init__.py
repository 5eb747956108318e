"""Training of learned agents: ``segway-train`` (PPO, SAC, TD3, RecurrentPPO with stable-baselines3).

Hyperparameters live in ``train/hyperparams/<algo>.yml`` keyed by env id (rl-zoo3 style); see
:mod:`train.config` for the typed configuration and :mod:`train.cli` for the command line.
"""
