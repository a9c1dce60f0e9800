"""Learning runs beside the paper's Table 3: final and maximum evaluation returns over seeds.

    python benchmarks/learning.py --algo qmix --task lbf/8x8-2p-3f-v0 --steps 2000000 --seeds 0 1 2
    python benchmarks/learning.py --algo vdn --steps 200000 --set learning_rate=0.001

Evaluates greedily every ``--eval-freq`` steps over ``--eval-episodes``
episodes and prints one row per seed and the mean +- std of the maximum
return (the paper's metric) beside the paper's value where it has one.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

import troupe_envs
from troupe_baselines import ALGORITHMS
from troupe_baselines.common.callbacks import EvalCallback

# Table 3 of Papoudakis et al. (maximum returns), for the tasks and algorithms of the value-based issue
PAPER = {
    ("lbf/8x8-2p-3f-v0", "iql"): 0.97,
    ("lbf/8x8-2p-3f-v0", "vdn"): 0.97,
    ("lbf/8x8-2p-3f-v0", "qmix"): 0.99,
    ("lbf/8x8-2p-2f-coop-v0", "iql"): 0.99,
    ("lbf/8x8-2p-2f-coop-v0", "vdn"): 0.98,
}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", choices=sorted(ALGORITHMS), default="qmix")
    parser.add_argument("--task", default="lbf/8x8-2p-3f-v0")
    parser.add_argument("--steps", type=int, default=2_000_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--eval-freq", type=int, default=50_000)
    parser.add_argument("--eval-episodes", type=int, default=100)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a hyperparameter")
    parser.add_argument("--log-dir", default=None, help="keep each seed's evaluations.npz under this folder")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    hyper = {
        k: json.loads(v) if v[:1].isdigit() or v in ("true", "false") else v
        for k, _, v in (s.partition("=") for s in args.set)
    }
    print(f"{args.algo} on {args.task}, {args.steps} steps, hyperparameters {hyper or 'default'}\n")
    print("| seed | final return | max return (step) | wall s |\n|---|---|---|---|")
    maxima = []
    for seed in args.seeds:
        model = ALGORITHMS[args.algo](troupe_envs.make(args.task), seed=seed, **hyper)
        log_path = None if args.log_dir is None else f"{args.log_dir}/{args.algo}-seed{seed}"
        evaluation = EvalCallback(
            troupe_envs.make(args.task), args.eval_freq, args.eval_episodes, log_path=log_path, verbose=1
        )
        start = time.perf_counter()
        model.learn(args.steps, callback=evaluation)
        evaluation.evaluate()
        means = [float(np.mean(r)) for r in evaluation.results]
        k = int(np.argmax(means))
        maxima.append(means[k])
        wall = time.perf_counter() - start
        print(f"| {seed} | {means[-1]:.3f} | {means[k]:.3f} ({evaluation.timesteps[k]}) | {wall:.0f} |", flush=True)
    paper = PAPER.get((args.task, args.algo))
    print(
        f"\nmaximum return over seeds: {np.mean(maxima):.3f} +- {np.std(maxima):.3f}; paper: {paper if paper else '-'}"
    )


if __name__ == "__main__":
    main()
