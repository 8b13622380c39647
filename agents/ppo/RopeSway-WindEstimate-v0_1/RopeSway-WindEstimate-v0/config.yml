batch_size: 4096
clip_range: 0.3
ent_coef: 0.0007781889059490084
env_kwargs:
  delay_steps_range:
  - 3
  - 8
  estimate: true
  max_episode_steps: 3000
  n_elements: 200
  noise_level_range:
  - 0.005
  - 0.02
  params:
    c_p: 0.0
    l_dp: 1.0
  plant: converged
  reward: decay_rate
  rope_variants:
  - c_p: 0.0
  - c_p: 0.002
  scenario: wind_random
gae_lambda: 0.95
gamma: 0.9999
learning_rate: lin_0.000436
n_envs: 32
n_epochs: 5
n_steps: 6000
n_timesteps: 5000000
normalize: true
policy: MlpPolicy
policy_kwargs:
  log_std_init: -2.4490142347731556
  net_arch:
  - 64
  - 64
