algo: sac
env: RopeSway-PaperRandom-v0
env_kwargs:
  scenario: random
gym_packages:
- ropesway_gym
n_timesteps: 200000
seed: 0
