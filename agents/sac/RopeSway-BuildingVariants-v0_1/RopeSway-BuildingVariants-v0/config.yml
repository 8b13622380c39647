batch_size: 256
buffer_size: 300000
ent_coef: auto
env_kwargs:
  delay_steps_range:
  - 3
  - 8
  noise_level_range:
  - 0.005
  - 0.02
  rope_variants:
  - c_p: 0.01
    l: 200.0
    m_e: 2500.0
  - c_p: 0.01
    l: 200.0
    m_e: 4500.0
  - c_p: 0.0315
    l: 200.0
    m_e: 2500.0
  - c_p: 0.0315
    l: 200.0
    m_e: 4500.0
  - c_p: 0.01
    l: 260.0
    m_e: 2500.0
  - c_p: 0.01
    l: 260.0
    m_e: 4500.0
  - c_p: 0.0315
    l: 260.0
    m_e: 2500.0
  - c_p: 0.0315
    l: 260.0
    m_e: 4500.0
  - c_p: 0.01
    l: 320.0
    m_e: 2500.0
  - c_p: 0.01
    l: 320.0
    m_e: 4500.0
  - c_p: 0.0315
    l: 320.0
    m_e: 2500.0
  - c_p: 0.0315
    l: 320.0
    m_e: 4500.0
  - c_p: 0.01
    l: 390.0
    m_e: 2500.0
  - c_p: 0.01
    l: 390.0
    m_e: 4500.0
  - c_p: 0.0315
    l: 390.0
    m_e: 2500.0
  - c_p: 0.0315
    l: 390.0
    m_e: 4500.0
  scenario: building_random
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
