algo: sac
env_id: SegwayMeasured-v0
n_timesteps: 200000
n_envs: 1
policy: MlpPolicy
normalize: true
normalize_kwargs:
  gamma: 0.995
  norm_reward: false
env_kwargs: {}
policy_kwargs:
  net_arch:
  - 64
  - 64
hyperparams:
  learning_rate: 0.001
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.995
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
history: 4
eval_freq: 20000
checkpoint_freq: 10000
