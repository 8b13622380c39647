algo: ppo
env: RopeSway-Building-v0
env_kwargs:
  delay_steps_range:
  - 3
  - 8
  noise_level_range:
  - 0.005
  - 0.02
  scenario: building_random
gym_packages:
- ropesway_gym
n_timesteps: 2000000
seed: 1
