"""How much of PPO's policy gradient is signal: why fine-tuning the clone of the law degrades (issue 30, item 4).

    python -m ropesway_gym.experiments.gradient_noise MODEL [MODEL ...] --name NAME [--batches 8] [--out DIR]

``MODEL`` is a ``train.py`` run's model file (``best_model.zip``, ``model.zip`` or a checkpoint's ``model.zip``),
with its normalisation statistics beside it as ``train.py`` keeps them. For each model this collects
``--batches`` rollout batches of the run's own size (``n_envs x n_steps``, in the env the run trained on, the
statistics frozen; ``--gap`` rollouts apart, 400 decisions by default, so that two batches are not of one stretch
of the same episodes), and for each batch PPO's policy gradient at the current policy: the gradient over the
policy network's weights (``mlp_extractor.policy_net`` and ``action_net``; not ``log_std``) of the surrogate
``-mean(A ratio)`` at ratio 1, the advantages ``A`` being the batch's GAE(``gamma``, ``gae_lambda``) normalised
as PPO normalises them. It reports:

- ``cosine``: the mean cosine similarity between the gradients of two different batches. 1: every batch points the
  same way; 0: the direction of one batch's gradient is noise. (For gradients ``g_k = s + n_k`` with independent
  noise, ``E cos ~ |s|^2 / (|s|^2 + E|n|^2)``.)
- ``snr``: ``|s|^2 / E|n|^2``, the squared mean gradient over the noise of one batch's, estimated without bias from
  the ``K`` batches (``|mean g|^2 - E|n|^2 / K`` over ``sum |g_k - mean g|^2 / (K - 1)``).
- the critic's explained variance on each batch (SB3's ``1 - Var[R - V] / Var[R]``).

With ``--reference K`` (issue 30: the horizon), it also collects ``K`` batches of whole episodes from their reset
(``--reference-envs`` ropes x the episode's length, ``gae_lambda = 1``: every advantage the discounted return to the
episode's end less the critic's value, which is then only a baseline) and reports, for the run's own gradients:

- ``cosine_reference``: the mean cosine between each of the run's batch gradients and the mean whole-episode
  gradient (the direction that raises the return over the whole episode, as far as ``K`` batches tell it);
- ``cosine_mean_reference``: the cosine between the means of the two;
- ``cosine_within_reference``: the mean cosine between two whole-episode batches (their own noise).

If the run's rollouts (512 x 16 decisions: 1.6 s, bootstrapped by a critic that explains nothing) see only the
first seconds of an action's consequences, their gradients point away from the whole-episode one: a cosine near 0
while the whole-episode batches agree among themselves.

A gradient whose cosine is near 0 moves the policy by noise: each update is a random step of the size the learning
rate and the clip allow, which from a policy near a (local) optimum can only lose, and loses more the more updates
there are. Writes ``gradient_noise_<NAME>.{json,md}``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ropesway_gym._checks import require
from ropesway_gym.experiments.bench import command_line
from ropesway_gym.experiments.stamp import describe, stamp


def _run_dir(model: Path) -> Path:
    """The run folder of ``model``: its own folder, or the run above a checkpoint set's."""
    return model.parent.parent.parent if model.parent.parent.name == "checkpoints" else model.parent


def _stats(model: Path) -> Path:
    """``train.py``'s statistics file of ``model``: ``best_vecnormalize.pkl`` beside ``best_model.zip``, else
    ``vecnormalize.pkl`` in the same folder."""
    return model.parent / ("best_vecnormalize.pkl" if model.name == "best_model.zip" else "vecnormalize.pkl")


def _gradient(model: Any, buf: Any, params: list[Any]) -> Any:
    """PPO's policy gradient at ratio 1 of the batch in ``buf`` over ``params`` (advantages normalised)."""
    import torch

    data = next(buf.get(batch_size=None))
    _, log_prob, _ = model.policy.evaluate_actions(data.observations, data.actions)
    adv = data.advantages
    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    loss = -(adv * torch.exp(log_prob - data.old_log_prob)).mean()
    g = torch.autograd.grad(loss, params)
    return torch.cat([x.flatten() for x in g]).detach().numpy().astype(np.float64)


def _take(model: Any, buf: Any, params: list[Any], ev: list[float], grads: list[Any], label: str, t0: float) -> None:
    """Append the value function's explained variance on the batch in ``buf`` to ``ev`` and :func:`_gradient` of it
    to ``grads``, and print ``label`` with the explained variance and the seconds since ``t0``."""
    from stable_baselines3.common.utils import explained_variance

    ev.append(float(explained_variance(buf.values.flatten(), buf.returns.flatten())))
    grads.append(_gradient(model, buf, params))
    print(f"{label}, explained variance {ev[-1]:.3f} ({time.perf_counter() - t0:.0f} s)", flush=True)


def _unit(G: Any) -> Any:
    return G / np.linalg.norm(G, axis=-1, keepdims=True)


def measure(
    model_path: Path, batches: int, gap: int = 24, seed: int = 0, reference: int = 0, reference_envs: int = 32
) -> dict[str, Any]:
    """The gradients of ``batches`` rollout batches of ``model_path``'s run at that model, and of ``reference``
    whole-episode batches of ``reference_envs`` ropes (module docstring)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.buffers import RolloutBuffer
    from stable_baselines3.common.vec_env import VecNormalize

    from ropesway_gym.rl.agents import read_zoo_yaml
    from ropesway_gym.rl.training import make_env

    require(batches >= 2, "batches", batches, "an integer >= 2 (two batches give one pair)")
    run = _run_dir(model_path)
    config = read_zoo_yaml(run / "config.yml")
    require(config.get("algo") == "ppo", "model", str(model_path), "a PPO run's model (its config.yml says ppo)")
    hp = config["hyperparams"]
    env = make_env(config["env"], config["env_kwargs"], int(hp["n_envs"]), seed, hp.get("vec_env", "native"))
    if hp.get("normalize"):
        env = VecNormalize.load(str(_stats(model_path)), env)
        env.training = False  # frozen statistics; rewards scaled as the critic was trained on them
    model = PPO.load(str(model_path), env=env, device="cpu", seed=seed)
    _, callback = model._setup_learn(10**12, None, reset_num_timesteps=True, progress_bar=False)
    callback.on_training_start(locals(), globals())
    params = [*model.policy.mlp_extractor.policy_net.parameters(), *model.policy.action_net.parameters()]
    grads: list[Any] = []
    ev: list[float] = []
    t0 = time.perf_counter()
    for k in range(batches):
        for _ in range(gap + 1):  # ``gap`` rollouts between two measured ones, so that they are not of one stretch
            model.collect_rollouts(env, callback, model.rollout_buffer, model.n_steps)
        _take(model, model.rollout_buffer, params, ev, grads, f"{model_path}: batch {k + 1}/{batches}", t0)
    env.close()
    G = np.stack(grads)
    unit = _unit(G)
    cos = unit @ unit.T
    pairs = cos[np.triu_indices(batches, 1)]
    mean = G.mean(axis=0)
    noise = float(((G - mean) ** 2).sum() / (batches - 1))  # E|n|^2 of one batch's gradient
    signal = float(mean @ mean - noise / batches)
    out: dict[str, Any] = {}
    if reference:
        length = int(config["env_kwargs"].get("max_episode_steps", 2000))
        ref_env = make_env(config["env"], config["env_kwargs"], reference_envs, seed + 1, hp.get("vec_env", "native"))
        if hp.get("normalize"):
            ref_env = VecNormalize.load(str(_stats(model_path)), ref_env)
            ref_env.training = False
        ref_buf = RolloutBuffer(length, model.observation_space, model.action_space, device="cpu", gamma=model.gamma,
                                gae_lambda=1.0, n_envs=reference_envs)  # fmt: skip
        ref: list[Any] = []
        ref_ev: list[float] = []
        for k in range(reference):  # whole episodes from their reset: the env truncates them at ``length``
            model._last_obs = ref_env.reset()  # type: ignore[assignment]
            model._last_episode_starts = np.ones(reference_envs, bool)
            model.collect_rollouts(ref_env, callback, ref_buf, length)
            label = f"{model_path}: whole-episode batch {k + 1}/{reference} ({reference_envs} x {length})"
            _take(model, ref_buf, params, ref_ev, ref, label, t0)
        ref_env.close()
        R = np.stack(ref)
        r_mean = _unit(R.mean(axis=0))
        within = (_unit(R) @ _unit(R).T)[np.triu_indices(reference, 1)] if reference > 1 else np.array([np.nan])
        out = {
            "reference": {"batches": reference, "envs": reference_envs, "steps": length, "explained_variance": ref_ev},
            "cosine_reference": float((unit @ r_mean).mean()),
            "cosine_reference_min_max": [float((unit @ r_mean).min()), float((unit @ r_mean).max())],
            "cosine_mean_reference": float(_unit(mean) @ r_mean),
            "cosine_within_reference": float(within.mean()),
        }
    return out | {
        "model": str(model_path),
        "batch": int(hp["n_envs"]) * int(model.n_steps),
        "gamma": float(model.gamma),
        "gae_lambda": float(model.gae_lambda),
        "gap": gap,
        "cosine": float(pairs.mean()),
        "cosine_min_max": [float(pairs.min()), float(pairs.max())],
        "snr": signal / noise,
        "grad_norm": float(np.linalg.norm(G, axis=1).mean()),
        "explained_variance": ev,
    }


def markdown(result: dict[str, Any]) -> str:
    lines = [
        f"# Policy-gradient noise: {result['name']}",
        "",
        f"Made by `{result['command']}` on {describe(result['stamp'])}. Per model: {result['batches']} rollout batches "
        f"of the run's size, {result['gap']} rollouts apart, in its training env (statistics frozen); per batch "
        "PPO's policy gradient "
        "at ratio 1 over the policy network's weights, advantages GAE-normalised as PPO does "
        "(`ropesway_gym.experiments.gradient_noise`). cosine: mean over pairs of batches (1 all alike, 0 noise); "
        "SNR: squared mean gradient over one batch's noise; EV: the critic's explained variance per batch.",
        "",
        "| model | batch | cosine (min, max) | SNR | explained variance (mean, min, max) |",
        "|---|---|---|---|---|",
    ]
    for r in result["models"]:
        ev = r["explained_variance"]
        lo, hi = r["cosine_min_max"]
        lines.append(f"| `{r['model']}` | {r['batch']} | {r['cosine']:.3f} ({lo:.3f}, {hi:.3f}) | {r['snr']:.3f} | "
                     f"{np.mean(ev):.3f} ({min(ev):.3f}, {max(ev):.3f}) |")  # fmt: skip
    refs = [r for r in result["models"] if "reference" in r]
    if refs:
        lines += [
            "",
            "Against whole episodes (`--reference`): per model, batches of whole episodes from their reset (ropes x "
            "the episode's length, `gae_lambda = 1`: each advantage the discounted return to the episode's end less "
            "the critic's value). Cosines of the run's batch gradients with the mean whole-episode gradient "
            "(mean, min, max), of the two means, and between two whole-episode batches (their own noise).",
            "",
            "| model | whole-episode batches | with the run's batches (min, max) | of the means "
            "| within whole episodes | whole-episode EV (mean) |",
            "|---|---|---|---|---|---|",
        ]
        for r in refs:
            ref = r["reference"]
            lo, hi = r["cosine_reference_min_max"]
            ev_ref = np.mean(ref["explained_variance"])
            lines.append(f"| `{r['model']}` | {ref['batches']} x {ref['envs']} x {ref['steps']} | "
                         f"{r['cosine_reference']:.3f} ({lo:.3f}, {hi:.3f}) | {r['cosine_mean_reference']:.3f} | "
                         f"{r['cosine_within_reference']:.3f} | {ev_ref:.3f} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m ropesway_gym.experiments.gradient_noise",
                                 description=(__doc__ or "").split("\n\n")[0])  # fmt: skip
    ap.add_argument("models", type=Path, nargs="+", metavar="MODEL", help="train.py run model files")
    ap.add_argument("--name", required=True, help="the report's name: gradient_noise_<NAME>.{json,md}")
    ap.add_argument("--batches", type=int, default=8, help="rollout batches per model (>= 2)")
    ap.add_argument("--gap", type=int, default=24, help="rollouts between two measured ones (default 24)")
    ap.add_argument(
        "--reference",
        type=int,
        default=0,
        metavar="K",
        help="also K batches of whole episodes, the direction the run's gradients are compared with",
    )
    ap.add_argument("--reference-envs", type=int, default=32, help="ropes per whole-episode batch (default 32)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("ropesway-results"), help="where the report goes")
    args = ap.parse_args(argv)
    if args.batches < 2:
        ap.error(f"--batches={args.batches} is not allowed: need at least 2")
    if args.gap < 0:
        ap.error(f"--gap={args.gap} is not allowed: need 0 or more")
    if args.reference < 0 or args.reference_envs < 1:
        ap.error(f"--reference={args.reference} --reference-envs={args.reference_envs} is not allowed: need "
                 "--reference >= 0 and --reference-envs >= 1")  # fmt: skip
    for m in args.models:
        if not m.is_file():
            ap.error(f"MODEL={str(m)!r} is not allowed: no such file")
    given = sys.argv[1:] if argv is None else argv
    command = command_line("", given, program="python -m ropesway_gym.experiments.gradient_noise")
    result: dict[str, Any] = {"name": args.name, "batches": args.batches, "gap": args.gap, "stamp": stamp(),
                              "command": command,
                              "models": []}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    for m in args.models:
        result["models"].append(measure(m, args.batches, args.gap, args.seed, args.reference, args.reference_envs))
        (args.out / f"gradient_noise_{args.name}.json").write_text(json.dumps(result, indent=1) + "\n")
        (args.out / f"gradient_noise_{args.name}.md").write_text(markdown(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
