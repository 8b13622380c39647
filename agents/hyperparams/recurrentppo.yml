# RecurrentPPO (sb3-contrib) hyperparameters in rl-baselines3-zoo's schema (see ppo.yml): one complete entry per
# env id, `default` for an env with no entry; every key zoo does not read itself goes to the RecurrentPPO
# constructor. Keys only train.py reads sit under `ropesway_gym`. An LSTM policy: the sensors are noisy and delayed,
# and the classical answer is a state estimator (ropesway_gym.control.observer).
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

# The shipped agents' own entries (agents/README.md): each id's agent was trained with exactly these, and its
# registered kwargs are the env it was trained on, so `rl_zoo3.train --env <id> -conf <this file>` trains it again
# (tests/test_zoo_layout.py checks both).
RopeSway-PaperRandom-v0:
  # the agent of agents/ppo_lstm/RopeSway-PaperRandom-v0_1 (seed 4)
  policy: MlpLstmPolicy
  n_timesteps: 400000
  n_envs: 64
  normalize: true
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    lstm_hidden_size: 64
    log_std_init: -0.5
RopeSway-Building-v0:
  # the agent of agents/ppo_lstm/RopeSway-Building-v0_1 (seed 4)
  policy: MlpLstmPolicy
  n_timesteps: 400000
  n_envs: 64
  normalize: true
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    lstm_hidden_size: 64
    log_std_init: -0.5
RopeSway-BuildingConverged-v0:
  # the agent of agents/ppo_lstm/RopeSway-BuildingConverged-v0_1 (seed 4)
  policy: MlpLstmPolicy
  n_timesteps: 400000
  n_envs: 64
  normalize: true
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    lstm_hidden_size: 64
    log_std_init: -0.5
RopeSway-CarTrip-v0:
  # the agent of agents/ppo_lstm/RopeSway-CarTrip-v0_1 (seed 1)
  policy: MlpLstmPolicy
  n_timesteps: 400000
  n_envs: 64
  normalize: true
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    lstm_hidden_size: 64
    log_std_init: -0.5
RopeSway-BuildingVariants-v0:
  # the agent of agents/ppo_lstm/RopeSway-BuildingVariants-v0_1 (seed 1)
  policy: MlpLstmPolicy
  n_timesteps: 400000
  n_envs: 64
  normalize: true
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    lstm_hidden_size: 64
    log_std_init: -0.5
RopeSway-DecayTrain-v0:
  # the agent of agents/ppo_lstm/RopeSway-DecayTrain-v0_1 (seed 2)
  policy: MlpLstmPolicy
  n_timesteps: 300000
  n_envs: 64
  normalize: true
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    lstm_hidden_size: 64
    log_std_init: -0.5
RopeSway-DecayEstimate-v0:
  # the agent of agents/ppo_lstm/RopeSway-DecayEstimate-v0_1 (seed 4)
  policy: MlpLstmPolicy
  n_timesteps: 900000
  n_envs: 64
  normalize: true
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    lstm_hidden_size: 64
    log_std_init: -0.5
RopeSway-WindTrain-v0:
  # the agent of agents/ppo_lstm/RopeSway-WindTrain-v0_1 (seed 1)
  policy: MlpLstmPolicy
  n_timesteps: 400000
  n_envs: 64
  normalize: true
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    lstm_hidden_size: 64
    log_std_init: -0.5
RopeSway-WindEstimate-v0:
  # the agent of agents/ppo_lstm/RopeSway-WindEstimate-v0_1 (seed 2)
  policy: MlpLstmPolicy
  n_timesteps: 400000
  n_envs: 64
  normalize: true
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    lstm_hidden_size: 64
    log_std_init: -0.5
RopeSway-DecayLong-v0:
  # the agent of agents/ppo_lstm/RopeSway-DecayLong-v0_1 (seed 4)
  policy: MlpLstmPolicy
  n_timesteps: 900000
  n_envs: 64
  normalize: true
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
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
  RopeSway-PaperRandom-v0:
    vec_env: native
    eval_freq: 80000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-Building-v0:
    vec_env: native
    eval_freq: 80000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-BuildingConverged-v0:
    vec_env: native
    eval_freq: 80000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-CarTrip-v0:
    vec_env: native
    eval_freq: 80000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-BuildingVariants-v0:
    vec_env: native
    eval_freq: 80000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-DecayTrain-v0:
    vec_env: native
    eval_freq: 60000
    n_eval_episodes: 10
    checkpoint_freq: 75000
  RopeSway-DecayEstimate-v0:
    vec_env: native
    eval_freq: 180000
    n_eval_episodes: 10
    checkpoint_freq: 225000
  RopeSway-WindTrain-v0:
    vec_env: native
    eval_freq: 80000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-WindEstimate-v0:
    vec_env: native
    eval_freq: 80000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-DecayLong-v0:
    vec_env: native
    eval_freq: 180000
    n_eval_episodes: 10
    checkpoint_freq: 225000
