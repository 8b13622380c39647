#!/usr/bin/env python
"""The converged plant's step cost against its size (:mod:`ropesway_gym.experiments.step_cost`; ``python -m
ropesway_gym.experiments.step_cost`` is the same command, with ``OPENBLAS_NUM_THREADS=1`` set by hand)."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: one core, no BLAS threads for small products

from ropesway_gym.experiments.step_cost import main

if __name__ == "__main__":
    main()
