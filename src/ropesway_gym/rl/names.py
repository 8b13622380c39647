"""The algorithms' names: this project's and rl-baselines3-zoo's. Plain Python (no Stable-Baselines3), so that the
command lines and the docs' catalogue read them without importing torch."""

#: rl-baselines3-zoo's names for algorithms this project names otherwise.
ZOO_ALGO_NAMES = {"ppo_lstm": "recurrentppo"}


def canonical_algo(algo: str) -> str:
    """This project's name for ``algo`` (zoo's ``ppo_lstm`` -> ``recurrentppo``); other names unchanged. Every
    ``--algo`` and ``--algos`` flag reads its value through this, so zoo's names work wherever ours do."""
    return ZOO_ALGO_NAMES.get(algo, algo) if isinstance(algo, str) else algo


def zoo_name(algo: str) -> str:
    """The name rl-baselines3-zoo gives ``algo`` (``recurrentppo`` -> ``ppo_lstm``): its ``--algo`` and the folder
    ``agents/<name>/`` where its ``enjoy -f agents`` looks."""
    return {v: k for k, v in ZOO_ALGO_NAMES.items()}.get(algo, algo)
