algo: ppo
env_id: SegwayTrain-v0
n_timesteps: 2000000
n_envs: 8
policy: MlpPolicy
normalize: true
normalize_kwargs:
  norm_reward: false
env_kwargs:
  start_margin: 0.9
  training_references:
    position_offset:
    - 0.0
    - 1.5
policy_kwargs:
  net_arch:
  - 64
  - 64
  activation_fn: tanh
  log_std_init: -2.0
hyperparams:
  n_steps: 512
  batch_size: 256
  gamma: 0.995
  gae_lambda: 0.98
  n_epochs: 10
  learning_rate: 0.0003
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
history: 0
eval_freq: 0
checkpoint_freq: 100000
