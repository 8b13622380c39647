algo: recurrentppo
env: RopeSway-v0
env_kwargs:
  scenario: random
gym_packages:
- ropesway_gym
n_timesteps: 400000
seed: 4
