#!/usr/bin/env python
"""``ropesway authority-budget`` as a script: the rope's own first-mode damping against the best passive damper
(:mod:`ropesway_gym.experiments.authority_budget`)."""

from ropesway_gym.experiments.authority_budget import main

if __name__ == "__main__":
    main()
