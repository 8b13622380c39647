algo: ppo
env: RopeSway-v0
init_from: /work/main/runs/clone/wind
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
seed: 0
n_timesteps: 2880000
hyperparams:
  policy: MlpPolicy
  n_timesteps: 5000000
  n_envs: 32
  normalize: true
  n_steps: 6000
  batch_size: 4096
  n_epochs: 5
  gamma: 0.9999
  gae_lambda: 0.95
  learning_rate: lin_0.000436
  clip_range: 0.3
  ent_coef: 0.0007781889059490084
  env_kwargs:
    scenario: random
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: -2.4490142347731556
  eval_freq: 576000
  n_eval_episodes: 10
  checkpoint_freq: 720000
  vec_env: native
  actor_hold: 384000
versions:
  python: 3.11.7
  ropesway_gym: 0.2.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
