# SAC hyperparameters keyed by env id (rl-zoo3 style). SAC costs about 30x more CPU per env step
# than PPO here (one gradient step per env step): on this shared 2-core machine it ran at ~40-100
# steps/s beside two PPO runs, so the budget is 2e5 steps (the zoo's run: 6e4, then --resume to 2e5).
# gamma = 0.995 (a 2 s horizon, halfway to PPO's 0.999: off-policy targets are noisier at long horizons).
Segway-v0:
  n_timesteps: !!float 2e5
  n_envs: 1
  policy: MlpPolicy
  normalize: true
  normalize_kwargs: {gamma: 0.995, norm_reward: false}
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
  eval_freq: 20000
  checkpoint_freq: 10000

# The history-based agent facing the Kalman-observer LQR: SAC on the last 4 noisy measurements and
# actions. PPO with the same history (1e6 steps, 4 or 10 steps of history) still fell in >90 % of
# its episodes; SAC balanced Segway-v0 after ~4e4 steps, so it gets the measured task. The zoo's
# run: 1.2e5 steps, then --resume to 2e5 (its training return was still improving).
SegwayMeasured-v0:
  n_timesteps: !!float 2e5
  n_envs: 1
  policy: MlpPolicy
  history: 4
  normalize: true
  normalize_kwargs: {gamma: 0.995, norm_reward: false}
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
  eval_freq: 20000
  checkpoint_freq: 10000

# SAC on the learnable formulation (segway_env/formulation.py, issue 13): error coordinates,
# reward -c per period, fall penalty 200 (2 s of 1 m error), training references like the scored
# ones, and every board disturbance family per episode (randomise: true). No training-time
# evaluator (eval_freq 0): checkpoints are chosen on the -v1 validation suite (train/validation.py).
Segway-v1:
  n_timesteps: !!float 8e4
  n_envs: 1
  policy: MlpPolicy
  normalize: true
  normalize_kwargs: {gamma: 0.995, norm_reward: false}
  env_kwargs: {randomise: true}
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
  eval_freq: 0
  checkpoint_freq: 5000

# The history agent of the learnable formulation: SAC on the last 4 -v1 measurements
# ([y_x - r, y_θ, ṙ, y_x]) and actions of SegwayMeasured-v1, every board family per episode.
SegwayMeasured-v1:
  n_timesteps: !!float 4e4
  n_envs: 1
  policy: MlpPolicy
  history: 4
  normalize: true
  normalize_kwargs: {gamma: 0.995, norm_reward: false}
  env_kwargs: {randomise: true}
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
  eval_freq: 0
  checkpoint_freq: 5000

# SAC on the training task SegwayTrain-v0 (segway_env/train_task.py, issue 22): reward at most 1 per
# period (alive bonus = the evaluator's fall charge, minus the cost), every board disturbance family,
# references shifted along the track by up to +-1.5 m (position_offset, as in ppo.yml: without it
# the policy weighed x above x - r and stopped at 0.38 of a 1 m step).
# 4 envs and one gradient step per 4 env steps (replay ratio 0.25): one step per env step ran at
# 56 env steps/s on the shared machine, too slow for three seeds of 1e5 steps in the budget.
SegwayTrain-v0:
  n_timesteps: !!float 2e5
  n_envs: 4
  policy: MlpPolicy
  normalize: true
  normalize_kwargs: {norm_reward: false}
  env_kwargs: {training_references: {position_offset: [0.0, 1.5]}}
  policy_kwargs: {net_arch: [64, 64]}
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 4000
  gamma: 0.99
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  eval_freq: 0
  checkpoint_freq: 20000
