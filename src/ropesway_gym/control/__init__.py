"""The classical laws: the Kalman observer of the damper point, the paper's Lyapunov controllers, passive dampers,
clipped LQR and negative stiffness, all behind Stable-Baselines3's ``predict``.
"""
