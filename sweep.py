"""``ropesway sweep`` as a script: seed grids and hyperparameter searches as Optuna studies
(:mod:`ropesway_gym.experiments.sweep`)."""

from ropesway_gym.experiments.sweep import main

if __name__ == "__main__":
    main()
