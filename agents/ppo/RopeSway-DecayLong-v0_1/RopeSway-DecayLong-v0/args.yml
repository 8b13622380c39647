algo: ppo
env: RopeSway-DecayLong-v0
env_kwargs:
  estimate: true
  max_episode_steps: 6000
  n_elements: 200
  params:
    c_p: 0.0
    l_dp: 1.0
  plant: converged
  reward: decay_rate
  scenario: free_random
gym_packages:
- ropesway_gym
n_timesteps: 2000000
seed: 2
