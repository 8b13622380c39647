batch_size: 512
clip_range: 0.2
ent_coef: 0.0
env_kwargs:
  scenario: random
gae_lambda: 0.95
gamma: 0.995
learning_rate: lin_3e-4
n_envs: 512
n_epochs: 10
n_steps: 16
n_timesteps: 5000000
normalize: true
policy: MlpPolicy
policy_kwargs:
  log_std_init: -0.5
  net_arch:
  - 64
  - 64
