#!/usr/bin/env python
"""``ropesway reproduce`` as a script: the paper's section 4 reproduced (:mod:`ropesway_gym.experiments.reproduce`)."""

from ropesway_gym.experiments.reproduce import main

if __name__ == "__main__":
    raise SystemExit(main())
