algo: ppo
env: RopeSway-v0
init_from: /work/main/runs/clone/raw
env_kwargs:
  scenario: free_random
  plant: converged
  n_elements: 200
  params:
    c_p: 0.0
    l_dp: 1.0
  max_episode_steps: 6000
  reward: decay_rate
  estimate: true
seed: 2
n_timesteps: 2000000
hyperparams:
  policy: MlpPolicy
  n_timesteps: 5000000
  n_envs: 512
  normalize: true
  n_steps: 16
  batch_size: 4096
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 1.0
  learning_rate: lin_1.56e-05
  clip_range: 0.1
  ent_coef: 4.569112545568755e-06
  env_kwargs:
    scenario: random
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: -0.8880981772056363
  eval_freq: 400000
  n_eval_episodes: 10
  checkpoint_freq: 500000
  vec_env: native
  actor_hold: 384000
versions:
  python: 3.11.7
  ropesway_gym: 0.2.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
