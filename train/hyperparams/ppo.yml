# PPO hyperparameters keyed by env id (rl-zoo3 style; read with yaml.safe_load).
# Starting point: rl-zoo3's continuous-control PPO settings (normalised observations and rewards,
# 2x64 tanh networks, GAE 0.95, 10 epochs), adapted to 1000-step episodes: gamma = 0.999 (a 10 s
# horizon). With gamma = 0.99 (a 1 s horizon) a 5e5-step run balanced but drove off the track on
# every episode: the fall penalty several seconds ahead was discounted to nothing. The zoo's run
# trained 1.5e6 steps and was resumed to 3e6 (the evaluator score was still rising: 0.17 at 1e6,
# 0.42 at 1.5e6).
Segway-v0:
  n_timesteps: !!float 3e6
  n_envs: 8
  policy: MlpPolicy
  normalize: true
  normalize_kwargs: {gamma: 0.999}
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.999
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  eval_freq: 250000
  checkpoint_freq: 125000

# PPO on the last 4 noisy measurements and actions (40 ms) of SegwayMeasured-v0, kept for users;
# not the zoo's history agent (that is SAC, see sac.yml): after 1e6 steps it still fell in > 90 %
# of its episodes, and with 10 steps of history (50 inputs) in every episode after 8e5 steps.
# RecurrentPPO trained at ~85 steps/s on this 2-core machine (an LSTM backward pass per
# minibatch), too slow for a 1e6-step budget.
SegwayMeasured-v0:
  n_timesteps: !!float 1.5e6
  n_envs: 8
  policy: MlpPolicy
  history: 4
  normalize: true
  normalize_kwargs: {gamma: 0.999}
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.999
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  eval_freq: 250000
  checkpoint_freq: 125000

# PPO on the learnable formulation (segway_env/formulation.py, issue 13): the Segway-v0 settings
# above on Segway-v1 with every board disturbance family per episode (randomise: true). No
# training-time evaluator: checkpoints are chosen on the -v1 validation suite (train/validation.py).
Segway-v1:
  n_timesteps: !!float 1e6
  n_envs: 8
  policy: MlpPolicy
  normalize: true
  normalize_kwargs: {gamma: 0.999}
  env_kwargs: {randomise: true}
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.999
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  eval_freq: 0
  checkpoint_freq: 100000

# PPO on the training task SegwayTrain-v0 (segway_env/train_task.py, issue 22): an alive bonus equal
# to the evaluator's fall charge, so an episode's return is 10 (100 - J), fall or not; every board
# disturbance family per episode (the env's default). References shifted along the track by up to
# +-1.5 m (position_offset): without it x and x - r are equal on hold episodes and before a step,
# and every PPO and SAC policy weighed them alike and stopped halfway on a 1 m step. Episodes that
# start beyond 0.9 of the tilt limit are redrawn (start_margin: falls no policy can avoid).
# gamma 0.995 (2 s) and gae_lambda 0.98 (an advantage horizon of 0.4 s at 100 Hz; 0.95 is 0.2 s).
# log_std_init -2 (σ 0.135): with σ 0.37 exploration alone costs an LQR 8.6 J and drops 6 riders of
# 40. Rewards are not normalised: they are at most 1 per period already, and VecNormalize's return
# statistic, inflated by the constant bonus over the episode, would shrink the tracking term.
# What else was tried is in agents/zoo/RECIPE.md.
SegwayTrain-v0:
  n_timesteps: !!float 2e6
  n_envs: 8
  policy: MlpPolicy
  normalize: true
  normalize_kwargs: {norm_reward: false}
  env_kwargs: {start_margin: 0.9, training_references: {position_offset: [0.0, 1.5]}}
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -2.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.995
  gae_lambda: 0.98
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  eval_freq: 0
  checkpoint_freq: 100000
