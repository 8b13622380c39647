algo: ppo
env: RopeSway-BuildingVariants-v0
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
gym_packages:
- ropesway_gym
n_timesteps: 2000000
seed: 0
