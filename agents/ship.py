#!/usr/bin/env python
"""``ropesway ship`` as a script: a trained run shipped as an agent folder in rl-baselines3-zoo's layout
(:mod:`ropesway_gym.experiments.ship`)."""

from ropesway_gym.experiments.ship import main

if __name__ == "__main__":
    main()
