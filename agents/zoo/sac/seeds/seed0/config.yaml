algo: sac
env_id: SegwayTrain-v0
n_timesteps: 200000
n_envs: 4
policy: MlpPolicy
normalize: true
normalize_kwargs:
  norm_reward: false
env_kwargs:
  training_references:
    position_offset:
    - 0.0
    - 1.5
policy_kwargs:
  net_arch:
  - 64
  - 64
hyperparams:
  learning_rate: 0.001
  buffer_size: 300000
  batch_size: 256
  learning_starts: 4000
  gamma: 0.99
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
history: 0
eval_freq: 0
checkpoint_freq: 20000
