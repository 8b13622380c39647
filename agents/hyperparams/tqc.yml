# TQC (sb3-contrib) hyperparameters in rl-baselines3-zoo's schema (see ppo.yml): one complete entry per env id,
# `default` for an env with no entry; every key zoo does not read itself goes to the TQC constructor. Keys only
# train.py reads sit under `ropesway_gym`. SAC's settings (sac.yml), with TQC's distributional critics: 25
# quantiles per critic, the top 2 per net dropped.
default: &default
  policy: MlpPolicy
  n_timesteps: 200000
  n_envs: 1
  normalize: false
  learning_rate: 3.0e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.99
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2

RopeSway-v0:
  <<: *default
  env_kwargs:
    scenario: random
  gamma: 0.995
  policy_kwargs:
    net_arch: [256, 256]
    n_quantiles: 25

ropesway_gym:
  default:
    eval_freq: 20000
    n_eval_episodes: 10
    checkpoint_freq: 20000
