# A2C hyperparameters in rl-baselines3-zoo's schema (see ppo.yml): one complete entry per env id, `default` for
# an env with no entry; every key of an entry that zoo does not read itself goes to the A2C constructor. Keys only
# train.py reads sit under `ropesway_gym`.
default: &default
  policy: MlpPolicy
  n_timesteps: 1000000
  n_envs: 8
  normalize: true
  n_steps: 8
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 7.0e-4
  ent_coef: 0.0

RopeSway-v0:
  # PPO's setting (ppo.yml): the native vector env, many short rollouts.
  <<: *default
  env_kwargs:
    scenario: random
  n_timesteps: 5000000
  n_envs: 256
  n_steps: 8
  learning_rate: lin_7e-4
  gamma: 0.995
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -0.5

ropesway_gym:
  default: &run
    eval_freq: 100000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-v0:
    <<: *run
    vec_env: native
