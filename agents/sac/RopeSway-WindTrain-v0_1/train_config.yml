algo: sac
env: RopeSway-v0
env_kwargs:
  scenario: wind_random
  plant: converged
  n_elements: 200
  params:
    c_p: 0.0
    l_dp: 1.0
  max_episode_steps: 3000
  reward: decay_rate
  noise_level_range:
  - 0.005
  - 0.02
  delay_steps_range:
  - 3
  - 8
  rope_variants:
  - c_p: 0.0
  - c_p: 0.002
seed: 1
n_timesteps: 200000
hyperparams:
  policy: MlpPolicy
  n_timesteps: 200000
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
  env_kwargs:
    scenario: random
  policy_kwargs:
    net_arch:
    - 64
    - 64
  eval_freq: 40000
  n_eval_episodes: 10
  checkpoint_freq: 50000
  vec_env: native
versions:
  python: 3.11.7
  ropesway_gym: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
