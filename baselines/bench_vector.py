#!/usr/bin/env python
"""The native vector env's throughput against the single env, SyncVectorEnv and Gymnasium's references
(:mod:`ropesway_gym.experiments.vector_throughput`; ``python -m ropesway_gym.experiments.vector_throughput`` is the
same command, with ``OPENBLAS_NUM_THREADS=1`` set by hand)."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: one core, no BLAS threads for small products

from ropesway_gym.experiments.vector_throughput import main

if __name__ == "__main__":
    main()
