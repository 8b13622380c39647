batch_size: 256
buffer_size: 300000
ent_coef: auto
env_kwargs:
  delay_steps_range:
  - 3
  - 8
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
gamma: 0.995
gradient_steps: 1
learning_rate: 0.0003
learning_starts: 5000
n_envs: 8
n_timesteps: 200000
normalize: false
policy: MlpPolicy
policy_kwargs:
  n_quantiles: 25
  net_arch:
  - 64
  - 64
tau: 0.005
top_quantiles_to_drop_per_net: 2
train_freq: 1
