"""The rope's physics: Galerkin and finite-element models, the integrator, the batched plants (static and moving car),
the plant as an LTI model, the boundary motion they integrate, and the PDE solved independently.
"""
