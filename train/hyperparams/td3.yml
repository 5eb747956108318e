# TD3 hyperparameters keyed by env id (rl-zoo3 style; exploration noise is set by segway-train's
# default of SB3, i.e. none unless action_noise is configured in code).
Segway-v0:
  n_timesteps: !!float 1.5e5
  n_envs: 1
  policy: MlpPolicy
  normalize: true
  normalize_kwargs: {gamma: 0.99, norm_reward: false}
  policy_kwargs: {net_arch: [64, 64]}
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  eval_freq: 25000
  checkpoint_freq: 25000
