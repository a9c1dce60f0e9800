"""Learning runs beside the paper's Table 3: final and maximum evaluation returns over seeds.

    python benchmarks/learning.py --algo qmix --task lbf/8x8-2p-3f-v0 --steps 2000000 --seeds 0 1 2
    python benchmarks/learning.py --algo vdn --steps 200000 --set learning_rate=0.001
    python benchmarks/learning.py --algo ia2c --vector --together      # make_vec; the seeds as one SeedGroup

Each seed trains on ``n_envs`` single envs (today's path), on ``troupe_envs.make_vec`` with
``--vector``, or with ``--together`` all seeds in one process as a ``SeedGroup`` (make_vec with
every seed's copies); the wall time is each seed's, or the group's for all of them.

Evaluates every ``--eval-freq`` steps over ``--eval-episodes`` episodes (as
each algorithm evaluates: value-based greedily, actor-critics and MADDPG by
sampling their policy) and prints one row per seed and the mean +- std of the
maximum return (the paper's metric) beside the paper's Table 3 value where it
has one.  The best of many noisy evaluations overstates a run; with
``--log-dir DIR --best-episodes 1000`` each seed's best model is kept and
re-evaluated over 1000 episodes, close to the paper's protocol (which takes
one step for all seeds, the one with the best mean).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

import troupe_envs
from troupe_baselines import ALGORITHMS, SeedGroup
from troupe_baselines.cli import parse_value
from troupe_baselines.common.callbacks import EvalCallback

# Table 3 of Papoudakis et al.: maximum returns (mean, std over ten seeds) for the tasks our issues target
PAPER = {
    ("lbf/8x8-2p-3f-v0", "iql"): (0.97, 0.02),
    ("lbf/8x8-2p-3f-v0", "ia2c"): (0.93, 0.03),
    ("lbf/8x8-2p-3f-v0", "maddpg"): (0.47, 0.08),
    ("lbf/8x8-2p-3f-v0", "coma"): (0.18, 0.04),
    ("lbf/8x8-2p-3f-v0", "central_v"): (0.93, 0.01),
    ("lbf/8x8-2p-3f-v0", "vdn"): (0.97, 0.01),
    ("lbf/8x8-2p-3f-v0", "qmix"): (0.99, 0.01),
    ("lbf/8x8-2p-2f-coop-v0", "iql"): (0.99, 0.01),
    ("lbf/8x8-2p-2f-coop-v0", "ia2c"): (0.89, 0.03),
    ("lbf/8x8-2p-2f-coop-v0", "central_v"): (0.89, 0.02),
    ("lbf/8x8-2p-2f-coop-v0", "vdn"): (0.98, 0.02),
    ("lbf/8x8-2p-2f-coop-v0", "qmix"): (0.82, 0.28),
    ("mpe/spread-v0", "iql"): (-642.47, 15.81),
    ("mpe/spread-v0", "ia2c"): (-397.0, 6.95),
    ("mpe/spread-v0", "maddpg"): (-383.56, 8.15),
    ("mpe/spread-v0", "coma"): (-549.32, 6.50),
    ("mpe/spread-v0", "central_v"): (-396.32, 2.18),
    ("mpe/spread-v0", "vdn"): (-640.06, 8.86),
    ("mpe/spread-v0", "qmix"): (-476.67, 23.80),
    ("mpe/speaker-listener-v0", "ia2c"): (-33.19, 14.22),
    ("mpe/speaker-listener-v0", "maddpg"): (-28.04, 3.36),
    ("mpe/adversary-pt-v0", "ia2c"): (21.85, 0.76),
    ("mpe/adversary-pt-v0", "maddpg"): (23.02, 2.69),
    ("mpe/predator-prey-pt-v0", "ia2c"): (95.06, 12.41),
    ("mpe/predator-prey-pt-v0", "maddpg"): (42.57, 26.46),
    ("rware/tiny-2ag-v0", "ia2c"): (17.88, 3.71),
    ("rware/tiny-4ag-v0", "ia2c"): (38.87, 10.09),
    ("rware/tiny-4ag-v0", "iql"): (13.15, 7.44),
}
ON_POLICY = {"ia2c", "central_v", "coma", "ippo", "mappo"}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", choices=sorted(ALGORITHMS), default="qmix")
    parser.add_argument("--task", default="lbf/8x8-2p-3f-v0")
    parser.add_argument("--steps", type=int, default=None, help="default: the paper's 2M (off-policy), 20M (on-policy)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--eval-freq", type=int, default=50_000)
    parser.add_argument("--eval-episodes", type=int, default=100)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a hyperparameter")
    parser.add_argument("--vector", action="store_true", help="train on troupe_envs.make_vec (n_envs copies)")
    parser.add_argument("--together", action="store_true", help="the seeds as one SeedGroup (implies --vector)")
    parser.add_argument(
        "--log-dir", default=None, help="keep each seed's evaluations.npz and best_model.zip under this folder"
    )
    parser.add_argument(
        "--best-episodes",
        type=int,
        default=0,
        help="re-evaluate each seed's best model over this many episodes (the paper: 1000; needs --log-dir)",
    )
    args = parser.parse_args(argv)
    if args.best_episodes and args.log_dir is None:
        parser.error("--best-episodes re-evaluates the saved best models: give --log-dir too")
    if args.steps is None:
        args.steps = 20_000_000 if args.algo in ON_POLICY else 2_000_000
    torch.set_num_threads(1)
    hyper = {k: parse_value(v) for k, _, v in (s.partition("=") for s in args.set)}
    print(f"{args.algo} on {args.task}, {args.steps} steps, hyperparameters {hyper or 'default'}\n")
    best_column = f" best model over {args.best_episodes} episodes |" if args.best_episodes else ""
    print(f"| seed | final return | max return (step) | wall s |{best_column}")
    print("|---|---|---|---|" + ("---|" if args.best_episodes else ""))
    maxima, reevaluated = [], []
    cls = ALGORITHMS[args.algo]
    n_envs = cls.config_class(**hyper).n_envs
    evaluations = {}
    for seed in args.seeds:
        log_path = None if args.log_dir is None else f"{args.log_dir}/{args.algo}-seed{seed}"
        evaluations[seed] = EvalCallback(
            troupe_envs.make(args.task),
            args.eval_freq,
            args.eval_episodes,
            log_path=log_path,
            best_model_save_path=log_path,
            verbose=1,
        )
    models, walls = {}, {}
    if args.together:
        start = time.perf_counter()
        envs = troupe_envs.make_vec(args.task, n_envs * len(args.seeds))
        group = SeedGroup(cls, envs, args.seeds, **hyper)
        group.learn(args.steps, callbacks=[[evaluations[s]] for s in args.seeds])
        for seed, model in zip(args.seeds, group.runs):
            evaluations[seed].evaluate()
            models[seed] = model
        walls = dict.fromkeys(args.seeds, time.perf_counter() - start)
    for seed in args.seeds:
        evaluation = evaluations[seed]
        if not args.together:
            envs = troupe_envs.make_vec(args.task, n_envs) if args.vector else lambda: troupe_envs.make(args.task)
            start = time.perf_counter()
            models[seed] = cls(envs, seed=seed, **hyper).learn(args.steps, callback=evaluation)
            evaluation.evaluate()
            walls[seed] = time.perf_counter() - start
        model = models[seed]
        means = [float(np.mean(r)) for r in evaluation.results]
        k = int(np.argmax(means))
        maxima.append(means[k])
        row = f"| {seed} | {means[-1]:.3f} | {means[k]:.3f} ({evaluation.timesteps[k]}) | {walls[seed]:.0f} |"
        if args.best_episodes:
            log_path = f"{args.log_dir}/{args.algo}-seed{seed}"
            best = type(model).load(f"{log_path}/best_model.zip")
            result = best.evaluate(troupe_envs.make(args.task), args.best_episodes, seed=10_000 + seed)
            reevaluated.append(result["mean_return"])
            row += f" {result['mean_return']:.3f} +- {result['std_return']:.3f} |"
        print(row, flush=True)
    if args.together:
        print(f"\nthe {len(args.seeds)} seeds trained together in one process: {walls[args.seeds[0]]:.0f} s wall")
    paper = PAPER.get((args.task, args.algo))
    reference = f"{paper[0]} +- {paper[1]}" if paper else "-"
    print(f"\nmaximum return over seeds: {np.mean(maxima):.3f} +- {np.std(maxima):.3f}; paper (Table 3): {reference}")
    if reevaluated:
        spread = f"{np.mean(reevaluated):.3f} +- {np.std(reevaluated):.3f}"
        print(f"best models over {args.best_episodes} episodes, each seed at its own best step: {spread}")


if __name__ == "__main__":
    main()
