# ARS (augmented random search, sb3-contrib) keyed by env id: a linear policy on the -v1
# error coordinates, trained on undiscounted returns, so the reward is made J-consistent
# (fall_cost_rate 10 = the evaluator's FALL_COST_RATE, fall_penalty 0: an episode's return is
# -100 J). Every board disturbance family per episode (randomise: true).
Segway-v1:
  n_timesteps: !!float 1e6
  n_envs: 1
  policy: LinearPolicy
  normalize: true
  normalize_kwargs: {norm_reward: false}
  env_kwargs: {randomise: true, fall_cost_rate: 10.0, fall_penalty: 0.0}
  n_delta: 8
  n_top: 4
  learning_rate: !!float 0.02
  delta_std: !!float 0.05
  zero_policy: true
  n_eval_episodes: 1
  eval_freq: 0
  checkpoint_freq: 50000
