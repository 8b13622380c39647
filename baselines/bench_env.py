#!/usr/bin/env python
"""Environment throughput, decisions per second (:mod:`ropesway_gym.experiments.throughput`; ``python -m
ropesway_gym.experiments.throughput`` is the same command)."""

from ropesway_gym.experiments.throughput import main

if __name__ == "__main__":
    main()
