batch_size: 512
clip_range: 0.2
ent_coef: 0.0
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
gamma: 0.995
learning_rate: lin_3e-4
n_envs: 512
n_epochs: 10
n_steps: 16
n_timesteps: 5000000
normalize: true
policy: MlpPolicy
policy_kwargs:
  log_std_init: -0.5
  net_arch:
  - 64
  - 64
