algo: ppo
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
  estimate: true
seed: 1
n_timesteps: 2000000
hyperparams:
  policy: MlpPolicy
  n_timesteps: 5000000
  n_envs: 512
  normalize: true
  n_steps: 16
  batch_size: 512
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
    log_std_init: -0.5
  eval_freq: 400000
  n_eval_episodes: 10
  checkpoint_freq: 500000
  vec_env: native
versions:
  python: 3.11.7
  ropesway_gym: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
