# The settings of train/hyperparams/ppo.yml in rl-zoo3's own format, for
#   python -m rl_zoo3.train --algo ppo --env Segway-v0 --gym-packages segway_env \
#       --conf-file train/hyperparams/rl_zoo3/ppo.yml
# Differences of format only (tests/train/test_rl_zoo3.py checks that the numbers are the same):
# normalisation is `normalize: {...}` (rl-zoo3 sets its gamma to the algorithm's), the tanh
# activation is SB3's default for PPO and so not written, the observation history is an
# `env_wrapper`, and evaluation / checkpoint periods are rl-zoo3's --eval-freq / --save-freq options.
Segway-v0:
  n_timesteps: !!float 3e6
  n_envs: 8
  policy: MlpPolicy
  normalize: {gamma: 0.999}
  policy_kwargs: {net_arch: [64, 64], log_std_init: -1.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.999
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5

SegwayMeasured-v0:
  n_timesteps: !!float 1.5e6
  n_envs: 8
  policy: MlpPolicy
  env_wrapper:
    - segway_env.history.HistoryObservation: {k: 4}
  normalize: {gamma: 0.999}
  policy_kwargs: {net_arch: [64, 64], log_std_init: -1.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.999
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
