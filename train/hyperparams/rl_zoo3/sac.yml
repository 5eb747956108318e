# The settings of train/hyperparams/sac.yml in rl-zoo3's own format, for
#   python -m rl_zoo3.train --algo sac --env Segway-v0 --gym-packages segway_env \
#       --conf-file train/hyperparams/rl_zoo3/sac.yml
# Differences of format only (tests/train/test_rl_zoo3.py checks that the numbers are the same):
# normalisation is `normalize: {...}` (rl-zoo3 sets its gamma to the algorithm's), the observation
# history is an `env_wrapper`, and evaluation / checkpoint periods are rl-zoo3's --eval-freq /
# --save-freq options.
Segway-v0:
  n_timesteps: !!float 2e5
  n_envs: 1
  policy: MlpPolicy
  normalize: {gamma: 0.995, norm_reward: false}
  policy_kwargs: {net_arch: [64, 64]}
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.995
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto

SegwayMeasured-v0:
  n_timesteps: !!float 2e5
  n_envs: 1
  policy: MlpPolicy
  env_wrapper:
    - segway_env.history.HistoryObservation: {k: 4}
  normalize: {gamma: 0.995, norm_reward: false}
  policy_kwargs: {net_arch: [64, 64]}
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.995
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
