#!/usr/bin/env python
"""``ropesway study`` as a script: the learned-agents study, its runs trained, evaluated and reported with rliable's
aggregate statistics (:mod:`ropesway_gym.experiments.study`)."""

from ropesway_gym.experiments.study import main

if __name__ == "__main__":
    main()
