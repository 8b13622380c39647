algo: ppo
env: RopeSway-WindEstimate-v0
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
gym_packages:
- ropesway_gym
n_timesteps: 2880000
seed: 0
