# PPO hyperparameters keyed by env id (rl-zoo3 style; read with yaml.safe_load).
# Starting point: rl-zoo3's continuous-control PPO settings (normalised observations and rewards,
# 2x64 tanh networks, GAE 0.95, 10 epochs), adapted to 1000-step episodes.
Segway-v0:
  n_timesteps: !!float 1e6
  n_envs: 8
  policy: MlpPolicy
  normalize: true
  normalize_kwargs: {gamma: 0.99}
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  eval_freq: 100000
  checkpoint_freq: 100000
