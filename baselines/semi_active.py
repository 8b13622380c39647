#!/usr/bin/env python
"""``ropesway semi-active`` as a script: semi-active control of the converged rope against the best classical references
(:mod:`ropesway_gym.experiments.semi_active`)."""

from ropesway_gym.experiments.semi_active import main

if __name__ == "__main__":
    main()
