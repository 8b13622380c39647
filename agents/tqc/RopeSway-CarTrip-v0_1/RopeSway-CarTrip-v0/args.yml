algo: tqc
env: RopeSway-CarTrip-v0
env_kwargs:
  delay_steps_range:
  - 3
  - 8
  noise_level_range:
  - 0.005
  - 0.02
  scenario: car_trip
gym_packages:
- ropesway_gym
n_timesteps: 120000
seed: 0
