# TD3 hyperparameters in rl-baselines3-zoo's schema (see ppo.yml): one complete entry per env id, `default` for an
# env with no entry; zoo's noise_type / noise_std give Gaussian exploration noise on the action; every other key zoo
# does not read itself goes to the TD3 constructor. Keys only train.py reads sit under `ropesway_gym`.
default: &default
  policy: MlpPolicy
  n_timesteps: 200000
  n_envs: 1
  normalize: false
  learning_rate: 1.0e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.99
  noise_type: normal
  noise_std: 0.1

RopeSway-v0:
  <<: *default
  env_kwargs:
    scenario: random
  gamma: 0.995
  policy_kwargs:
    net_arch: [256, 256]

ropesway_gym:
  default:
    eval_freq: 20000
    n_eval_episodes: 10
    checkpoint_freq: 20000
