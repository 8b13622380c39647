# RecurrentPPO (sb3-contrib) hyperparameters in rl-baselines3-zoo's schema (see ppo.yml): one complete entry per
# env id, `default` for an env with no entry; every key zoo does not read itself goes to the RecurrentPPO
# constructor. Keys only train.py reads sit under `ropesway_gym`. An LSTM policy: the sensors are noisy and delayed,
# and the classical answer is a state estimator (ropesway_gym.observer).
default: &default
  policy: MlpLstmPolicy
  n_timesteps: 1000000
  n_envs: 8
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0

RopeSway-v0:
  <<: *default
  env_kwargs:
    scenario: random
  n_timesteps: 5000000
  n_envs: 64
  n_steps: 128
  batch_size: 1024
  learning_rate: lin_3e-4
  gamma: 0.995
  policy_kwargs:
    net_arch: [64, 64]
    lstm_hidden_size: 64
    log_std_init: -0.5

ropesway_gym:
  default: &run
    eval_freq: 100000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-v0:
    <<: *run
    vec_env: native
