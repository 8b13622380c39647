batch_size: 256
buffer_size: 300000
ent_coef: auto
env_kwargs:
  scenario: random
gamma: 0.995
gradient_steps: 1
learning_rate: 0.0003
learning_starts: 5000
n_envs: 1
n_timesteps: 200000
normalize: false
policy: MlpPolicy
policy_kwargs:
  net_arch:
  - 256
  - 256
tau: 0.005
train_freq: 1
