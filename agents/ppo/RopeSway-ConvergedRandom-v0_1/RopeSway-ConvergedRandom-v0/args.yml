algo: ppo
env: RopeSway-ConvergedRandom-v0
env_kwargs:
  plant: converged
  scenario: random
gym_packages:
- ropesway_gym
n_timesteps: 5000000
seed: 0
