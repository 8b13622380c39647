algo: recurrentppo
env: RopeSway-v0
env_kwargs:
  scenario: building_random
  noise_level_range:
  - 0.005
  - 0.02
  delay_steps_range:
  - 3
  - 8
seed: 4
n_timesteps: 400000
hyperparams:
  policy: MlpLstmPolicy
  n_timesteps: 5000000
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
  env_kwargs:
    scenario: random
  policy_kwargs:
    net_arch:
    - 64
    - 64
    lstm_hidden_size: 64
    log_std_init: -0.5
  eval_freq: 80000
  n_eval_episodes: 10
  checkpoint_freq: 100000
  vec_env: native
versions:
  python: 3.11.7
  ropesway_gym: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
