#!/usr/bin/env python
"""``ropesway converged-plant`` as a script: the converged plant's convergence study
(:mod:`ropesway_gym.experiments.converged_plant`)."""

from ropesway_gym.experiments.converged_plant import main

if __name__ == "__main__":
    main()
