#!/usr/bin/env python
"""``ropesway building`` as a script: every policy on the building families, on the paper plant and on the converged
rope's wind tasks (:mod:`ropesway_gym.experiments.building`)."""

from ropesway_gym.experiments.building import main

if __name__ == "__main__":
    main()
