#!/usr/bin/env python
"""The speed-up of ``ropesway sweep``'s workers (:mod:`ropesway_gym.experiments.sweep_speedup`; ``python -m
ropesway_gym.experiments.sweep_speedup`` is the same command)."""

from ropesway_gym.experiments.sweep_speedup import main

if __name__ == "__main__":
    main()
