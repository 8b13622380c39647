#!/usr/bin/env python
"""``ropesway decay-objective`` as a script: the learned agents' training objective against decay_1m's metric
(:mod:`ropesway_gym.experiments.decay_objective`)."""

from ropesway_gym.experiments.decay_objective import main

if __name__ == "__main__":
    main()
