"""Train a Stable-Baselines3 agent on RopeSway: ``python train.py ...`` is ``ropesway train ...``.

The training logic is :mod:`ropesway_gym.rl.training`; ``python train.py --help`` lists the options.
"""

from ropesway_gym.rl.training import main

if __name__ == "__main__":
    main()
