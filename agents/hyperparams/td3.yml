# TD3 hyperparameters, rl-baselines3-zoo format: `default`, updated by the entry keyed by the env id.
# Run keys as in ppo.yml, and zoo's noise_type / noise_std (Gaussian exploration noise on the action);
# everything else goes to the TD3 constructor.
default:
  policy: MlpPolicy
  n_timesteps: 200000
  n_envs: 1
  normalize: false
  learning_rate: 1.0e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  train_freq: 1
  gradient_steps: 1
  tau: 0.005
  gamma: 0.99
  noise_type: normal
  noise_std: 0.1
  eval_freq: 20000
  n_eval_episodes: 10
  checkpoint_freq: 20000

RopeSway-v0:
  # As sac.yml: the benchmark's environment, training episodes from the "random" scenario.
  env_kwargs:
    scenario: random
  gamma: 0.995
  policy_kwargs:
    net_arch: [256, 256]
