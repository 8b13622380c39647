algo: tqc
env: RopeSway-v0
env_kwargs:
  scenario: random
gym_packages:
- ropesway_gym
n_timesteps: 120000
seed: 3
