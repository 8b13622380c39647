algo: ppo
env: RopeSway-WindEstimate-v0
env_kwargs: {}
seed: 0
n_timesteps: 0
hyperparams:
  policy: MlpPolicy
  n_timesteps: 2000000
  n_envs: 512
  normalize: true
  n_steps: 16
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: -0.5
  vec_env: native
  eval_freq: 400000
  n_eval_episodes: 10
  checkpoint_freq: 500000
cloning:
  expert: negative_stiffness
  rounds: 4
  steps: 3000
  n_envs: 128
  epochs: 30
