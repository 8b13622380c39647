# PPO hyperparameters in rl-baselines3-zoo's schema: one complete entry per env id, and `default` for an env with no
# entry (zoo's rule, and train.py's: entries are never merged at run time; `<<: *default` merges them when the file
# is read, with YAML's merge key). `python -m rl_zoo3.train --algo ppo --env RopeSway-v0 --gym-packages ropesway_gym
# -conf agents/hyperparams/ppo.yml` reads it as it is. Zoo's keys: n_timesteps, policy, n_envs, normalize (true, or
# a mapping of VecNormalize arguments), env_kwargs; every other key of an entry goes to the PPO constructor;
# policy_kwargs is a mapping; `lin_<value>` is a linear schedule from value to 0. Numbers are written so that YAML
# 1.1 reads them as numbers (3.0e-4, not 3e-4).
#
# Keys only train.py reads sit under `ropesway_gym`, an entry zoo never reads: vec_env (dummy | subproc | native:
# RopeSway's batched vector env), eval_freq / checkpoint_freq (in env steps, all envs together), n_eval_episodes.
default: &default
  policy: MlpPolicy
  n_timesteps: 1000000
  n_envs: 8
  normalize: true
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0

RopeSway-v0:
  # The benchmark's environment as it is (noise, filter, delay, sampling, action mapping); training episodes
  # from the "random" scenario. One sway period is ~128 decisions: gamma 0.995 looks ~200 decisions ahead.
  # The native vector env steps 512 episodes in one call (short rollouts of 16 decisions each, bootstrapped
  # by the value function; 8192 samples per update as with 256 x 32, which reached -303.0 against -289.7 for
  # this one, and whose env took 5.1% of the wall time against the 5% target); the learning rate decays
  # linearly to 0 (a constant 3e-4 with 8 envs x 256 steps peaked at 0.5M steps and then fell back).
  <<: *default
  env_kwargs:
    scenario: random
  n_timesteps: 5000000
  n_envs: 512
  n_steps: 16
  batch_size: 512
  learning_rate: lin_3e-4
  gamma: 0.995
  gae_lambda: 0.95
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -0.5

# The shipped agents' own entries (agents/README.md): each id's agent was trained with exactly these, and its
# registered kwargs are the env it was trained on, so `rl_zoo3.train --env <id> -conf <this file>` trains it again
# (tests/test_zoo_layout.py checks both).
RopeSway-PaperRandom-v0:
  # the agent of agents/ppo/RopeSway-PaperRandom-v0_1 (seed 4)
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
    net_arch: [64, 64]
    log_std_init: -0.5
RopeSway-ConvergedRandom-v0:
  # the agent of agents/ppo/RopeSway-ConvergedRandom-v0_1 (seed 0)
  policy: MlpPolicy
  n_timesteps: 5000000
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
    net_arch: [64, 64]
    log_std_init: -0.5
RopeSway-Building-v0:
  # the agent of agents/ppo/RopeSway-Building-v0_1 (seed 1)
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
    net_arch: [64, 64]
    log_std_init: -0.5
RopeSway-BuildingConverged-v0:
  # the agent of agents/ppo/RopeSway-BuildingConverged-v0_1 (seed 0)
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
    net_arch: [64, 64]
    log_std_init: -0.5
RopeSway-CarTrip-v0:
  # the agent of agents/ppo/RopeSway-CarTrip-v0_1 (seed 1)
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
    net_arch: [64, 64]
    log_std_init: -0.5
RopeSway-BuildingVariants-v0:
  # the agent of agents/ppo/RopeSway-BuildingVariants-v0_1 (seed 0)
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
    net_arch: [64, 64]
    log_std_init: -0.5
RopeSway-DecayTrain-v0:
  # the agent of agents/ppo/RopeSway-DecayTrain-v0_1 (seed 3)
  policy: MlpPolicy
  n_timesteps: 1000000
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
    net_arch: [64, 64]
    log_std_init: -0.5
RopeSway-DecayEstimate-v0:
  # the agent of agents/ppo/RopeSway-DecayEstimate-v0_1 (seed 1)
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
    net_arch: [64, 64]
    log_std_init: -0.5
RopeSway-WindTrain-v0:
  # the agent of agents/ppo/RopeSway-WindTrain-v0_1 (seed 3)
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
    net_arch: [64, 64]
    log_std_init: -0.5
RopeSway-WindEstimate-v0:
  # the agent of agents/ppo/RopeSway-WindEstimate-v0_1 (seed 0): the learned study's wind_clone_final, the settings
  # of trial 30 of the search search_ppo_wind_clone_long_task (baselines/results/search/). It starts from the
  # behaviour clone of negative stiffness on the wind (`ropesway clone --family wind`, then `ropesway train ...
  # --init-from runs/clone/wind`; `ropesway study --setups wind_clone_final` does both); rl_zoo3.train with this
  # entry starts from a random policy instead.
  policy: MlpPolicy
  n_timesteps: 2880000
  n_envs: 32
  normalize: true
  n_steps: 6000
  batch_size: 4096
  n_epochs: 5
  gamma: 0.9999
  gae_lambda: 0.95
  learning_rate: lin_0.000436
  clip_range: 0.3
  ent_coef: 0.0007781889059490084
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -2.4490142347731556

RopeSway-DecayLong-v0:
  # the agent of agents/ppo/RopeSway-DecayLong-v0_1 (seed 2): the learned study's decay_clone_search, the settings
  # of trial 19 of the search search_ppo_decay_clone_long_task (baselines/results/search/). It starts from the
  # behaviour clone of negative stiffness (`ropesway clone --family decay --variants raw`, then `ropesway train
  # ... --init-from runs/clone/raw`; `ropesway study --setups decay_clone_search` does both); rl_zoo3.train with
  # this entry starts from a random policy instead.
  policy: MlpPolicy
  n_timesteps: 2000000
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
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -0.8880981772056363

ropesway_gym:
  default: &run
    eval_freq: 100000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-v0:
    <<: *run
    vec_env: native
    # Validation every 500k steps (10 points per run): each is 10 episodes x 2000 decisions in a 10-env batch, where
    # a step costs ~0.2 ms of Python whatever the batch; every 250k it was 38% of the env's share of wall time.
    eval_freq: 500000
  RopeSway-PaperRandom-v0:
    vec_env: native
    eval_freq: 400000
    n_eval_episodes: 10
    checkpoint_freq: 500000
  RopeSway-ConvergedRandom-v0:
    vec_env: native
    eval_freq: 500000
    n_eval_episodes: 10
    checkpoint_freq: 100000
  RopeSway-Building-v0:
    vec_env: native
    eval_freq: 400000
    n_eval_episodes: 10
    checkpoint_freq: 500000
  RopeSway-BuildingConverged-v0:
    vec_env: native
    eval_freq: 400000
    n_eval_episodes: 10
    checkpoint_freq: 500000
  RopeSway-CarTrip-v0:
    vec_env: native
    eval_freq: 400000
    n_eval_episodes: 10
    checkpoint_freq: 500000
  RopeSway-BuildingVariants-v0:
    vec_env: native
    eval_freq: 400000
    n_eval_episodes: 10
    checkpoint_freq: 500000
  RopeSway-DecayTrain-v0:
    vec_env: native
    eval_freq: 200000
    n_eval_episodes: 10
    checkpoint_freq: 250000
  RopeSway-DecayEstimate-v0:
    vec_env: native
    eval_freq: 400000
    n_eval_episodes: 10
    checkpoint_freq: 500000
  RopeSway-WindTrain-v0:
    vec_env: native
    eval_freq: 400000
    n_eval_episodes: 10
    checkpoint_freq: 500000
  RopeSway-WindEstimate-v0:
    vec_env: native
    eval_freq: 576000
    n_eval_episodes: 10
    checkpoint_freq: 720000
    actor_hold: 384000
  RopeSway-DecayLong-v0:
    vec_env: native
    eval_freq: 400000
    n_eval_episodes: 10
    checkpoint_freq: 500000
    actor_hold: 384000
