batch_size: 4096
clip_range: 0.1
ent_coef: 4.569112545568755e-06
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
gae_lambda: 1.0
gamma: 0.995
learning_rate: lin_1.56e-05
n_envs: 512
n_epochs: 5
n_steps: 16
n_timesteps: 5000000
normalize: true
policy: MlpPolicy
policy_kwargs:
  log_std_init: -0.8880981772056363
  net_arch:
  - 64
  - 64
