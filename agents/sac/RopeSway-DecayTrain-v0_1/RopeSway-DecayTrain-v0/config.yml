batch_size: 256
buffer_size: 300000
ent_coef: auto
env_kwargs:
  max_episode_steps: 2000
  n_elements: 200
  params:
    c_p: 0.0
    l_dp: 1.0
  plant: converged
  reward: decay_rate
  scenario: free_random
gamma: 0.995
gradient_steps: 1
learning_rate: 0.0003
learning_starts: 5000
n_envs: 8
n_timesteps: 200000
normalize: false
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 64
  - 64
tau: 0.005
train_freq: 1
