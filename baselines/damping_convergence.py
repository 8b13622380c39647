#!/usr/bin/env python
"""``ropesway damping-convergence`` as a script: the first mode's damping from a damper near the car against the
number of modes (:mod:`ropesway_gym.experiments.damping_convergence`)."""

from ropesway_gym.experiments.damping_convergence import main

if __name__ == "__main__":
    main()
