#!/usr/bin/env python
"""Sway while the car travels through the resonant length, passive dampers on both plants
(:mod:`ropesway_gym.experiments.car_trip_passive`; ``python -m ropesway_gym.experiments.car_trip_passive`` is the same
command)."""

from ropesway_gym.experiments.car_trip_passive import main

if __name__ == "__main__":
    main()
