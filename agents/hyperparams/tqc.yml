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

# The shipped agents' own entries (agents/README.md): each id's agent was trained with exactly these, and its
# registered kwargs are the env it was trained on, so `rl_zoo3.train --env <id> -conf <this file>` trains it again
# (tests/test_zoo_layout.py checks both).
RopeSway-PaperRandom-v0:
  # the agent of agents/tqc/RopeSway-PaperRandom-v0_1 (seed 3)
  policy: MlpPolicy
  n_timesteps: 120000
  n_envs: 8
  normalize: false
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.995
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch: [64, 64]
    n_quantiles: 25
RopeSway-Building-v0:
  # the agent of agents/tqc/RopeSway-Building-v0_1 (seed 4)
  policy: MlpPolicy
  n_timesteps: 120000
  n_envs: 8
  normalize: false
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.995
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch: [64, 64]
    n_quantiles: 25
RopeSway-BuildingConverged-v0:
  # the agent of agents/tqc/RopeSway-BuildingConverged-v0_1 (seed 0)
  policy: MlpPolicy
  n_timesteps: 120000
  n_envs: 8
  normalize: false
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.995
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch: [64, 64]
    n_quantiles: 25
RopeSway-CarTrip-v0:
  # the agent of agents/tqc/RopeSway-CarTrip-v0_1 (seed 0)
  policy: MlpPolicy
  n_timesteps: 120000
  n_envs: 8
  normalize: false
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.995
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch: [64, 64]
    n_quantiles: 25
RopeSway-BuildingVariants-v0:
  # the agent of agents/tqc/RopeSway-BuildingVariants-v0_1 (seed 1)
  policy: MlpPolicy
  n_timesteps: 120000
  n_envs: 8
  normalize: false
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.995
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch: [64, 64]
    n_quantiles: 25
RopeSway-DecayTrain-v0:
  # the agent of agents/tqc/RopeSway-DecayTrain-v0_1 (seed 2)
  policy: MlpPolicy
  n_timesteps: 90000
  n_envs: 8
  normalize: false
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.995
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch: [64, 64]
    n_quantiles: 25
RopeSway-DecayEstimate-v0:
  # the agent of agents/tqc/RopeSway-DecayEstimate-v0_1 (seed 2)
  policy: MlpPolicy
  n_timesteps: 90000
  n_envs: 8
  normalize: false
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.995
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch: [64, 64]
    n_quantiles: 25
RopeSway-WindTrain-v0:
  # the agent of agents/tqc/RopeSway-WindTrain-v0_1 (seed 2)
  policy: MlpPolicy
  n_timesteps: 120000
  n_envs: 8
  normalize: false
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.995
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch: [64, 64]
    n_quantiles: 25
RopeSway-WindEstimate-v0:
  # the agent of agents/tqc/RopeSway-WindEstimate-v0_1 (seed 4)
  policy: MlpPolicy
  n_timesteps: 120000
  n_envs: 8
  normalize: false
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.995
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch: [64, 64]
    n_quantiles: 25

ropesway_gym:
  default:
    eval_freq: 20000
    n_eval_episodes: 10
    checkpoint_freq: 20000
  RopeSway-PaperRandom-v0:
    vec_env: native
    eval_freq: 24000
    n_eval_episodes: 10
    checkpoint_freq: 30000
  RopeSway-Building-v0:
    vec_env: native
    eval_freq: 24000
    n_eval_episodes: 10
    checkpoint_freq: 30000
  RopeSway-BuildingConverged-v0:
    vec_env: native
    eval_freq: 24000
    n_eval_episodes: 10
    checkpoint_freq: 30000
  RopeSway-CarTrip-v0:
    vec_env: native
    eval_freq: 24000
    n_eval_episodes: 10
    checkpoint_freq: 30000
  RopeSway-BuildingVariants-v0:
    vec_env: native
    eval_freq: 24000
    n_eval_episodes: 10
    checkpoint_freq: 30000
  RopeSway-DecayTrain-v0:
    vec_env: native
    eval_freq: 18000
    n_eval_episodes: 10
    checkpoint_freq: 22500
  RopeSway-DecayEstimate-v0:
    vec_env: native
    eval_freq: 18000
    n_eval_episodes: 10
    checkpoint_freq: 22500
  RopeSway-WindTrain-v0:
    vec_env: native
    eval_freq: 24000
    n_eval_episodes: 10
    checkpoint_freq: 30000
  RopeSway-WindEstimate-v0:
    vec_env: native
    eval_freq: 24000
    n_eval_episodes: 10
    checkpoint_freq: 30000
