#!/usr/bin/env python
"""``ropesway decay-rates`` as a script: equivalent first-mode damping of the reference policies in a free decay of the
converged rope (:mod:`ropesway_gym.experiments.decay_rates`)."""

from ropesway_gym.experiments.decay_rates import main

if __name__ == "__main__":
    main()
