#!/usr/bin/env python
"""Speed where users feel it, against an earlier commit (:mod:`ropesway_gym.experiments.speed_compare`; ``python -m
ropesway_gym.experiments.speed_compare`` is the same command)."""

from ropesway_gym.experiments.speed_compare import main

if __name__ == "__main__":
    main()
