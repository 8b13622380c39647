algo: ppo
env: RopeSway-v0
env_kwargs:
  scenario: building_random
  noise_level_range:
  - 0.005
  - 0.02
  delay_steps_range:
  - 3
  - 8
  rope_variants:
  - l: 200.0
    c_p: 0.01
    m_e: 2500.0
  - l: 200.0
    c_p: 0.01
    m_e: 4500.0
  - l: 200.0
    c_p: 0.0315
    m_e: 2500.0
  - l: 200.0
    c_p: 0.0315
    m_e: 4500.0
  - l: 260.0
    c_p: 0.01
    m_e: 2500.0
  - l: 260.0
    c_p: 0.01
    m_e: 4500.0
  - l: 260.0
    c_p: 0.0315
    m_e: 2500.0
  - l: 260.0
    c_p: 0.0315
    m_e: 4500.0
  - l: 320.0
    c_p: 0.01
    m_e: 2500.0
  - l: 320.0
    c_p: 0.01
    m_e: 4500.0
  - l: 320.0
    c_p: 0.0315
    m_e: 2500.0
  - l: 320.0
    c_p: 0.0315
    m_e: 4500.0
  - l: 390.0
    c_p: 0.01
    m_e: 2500.0
  - l: 390.0
    c_p: 0.01
    m_e: 4500.0
  - l: 390.0
    c_p: 0.0315
    m_e: 2500.0
  - l: 390.0
    c_p: 0.0315
    m_e: 4500.0
seed: 0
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
