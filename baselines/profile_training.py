#!/usr/bin/env python
"""The share of training wall time spent in the environment (:mod:`ropesway_gym.experiments.profile_training`;
``python -m ropesway_gym.experiments.profile_training`` is the same command)."""

from ropesway_gym.experiments.profile_training import main

if __name__ == "__main__":
    main()
