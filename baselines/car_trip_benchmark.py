#!/usr/bin/env python
"""``ropesway car-trip`` as a script: every policy while the car travels through resonance
(:mod:`ropesway_gym.experiments.car_trip`)."""

from ropesway_gym.experiments.car_trip import main

if __name__ == "__main__":
    main()
