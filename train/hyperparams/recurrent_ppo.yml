# RecurrentPPO (sb3-contrib) keyed by env id: the history-based agent that faces the
# Kalman-observer LQR on the noisy position and tilt measurements of SegwayMeasured-v0.
SegwayMeasured-v0:
  n_timesteps: !!float 1e6
  n_envs: 8
  policy: MlpLstmPolicy
  normalize: true
  normalize_kwargs: {gamma: 0.99}
  policy_kwargs: {net_arch: [64, 64], lstm_hidden_size: 64, activation_fn: tanh, log_std_init: -1.0}
  n_steps: 256
  batch_size: 512
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  eval_freq: 100000
  checkpoint_freq: 100000
