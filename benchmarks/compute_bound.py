"""The arithmetic under the training speed: torch FLOPs per env step, beside one core's matrix-multiply rate.

    python benchmarks/compute_bound.py                          # IA2C, Central-V, IPPO, IQL, VDN, QMIX on LBF 8x8
    python benchmarks/compute_bound.py --task rware/tiny-4ag-v0 --algos ia2c mappo --steps 40000
    python benchmarks/compute_bound.py --algos ia2c central_v --copies 256    # n_envs=256

Each algorithm trains with its defaults (the paper's networks and update schedule) on
``troupe_envs.make_vec(task, n_envs)`` (``--copies`` sets ``n_envs``), one torch thread.  After
a warm-up, ``learn`` runs once under torch's ``FlopCounterMode`` (the FLOPs of every matrix
product of the updates and of any acting done in torch; acting in numpy is not counted, so the
count is a lower bound) and once timed.  The table gives the FLOPs per env step, the steps/s,
the FLOP rate that reached, and the bound that one core's large single-precision matrix
multiply (``--gemm`` x ``--gemm``, the best a core does) puts on the steps/s: no implementation
of the same arithmetic on this core goes faster, whatever the env or the batching does.
"""

from __future__ import annotations

import argparse
import time

import torch
from torch.utils.flop_counter import FlopCounterMode

import troupe_envs
from troupe_baselines import ALGORITHMS


def gemm_rate(size: int, seconds: float = 0.5) -> float:
    """FLOP/s of a ``size`` x ``size`` float32 matrix product on this thread (best of the repeats)."""
    a, b = torch.randn(size, size), torch.randn(size, size)
    a @ b
    best, end = 0.0, time.perf_counter() + seconds
    while time.perf_counter() < end:
        start = time.perf_counter()
        a @ b
        best = max(best, 2 * size**3 / (time.perf_counter() - start))
    return best


def measure(algo: str, task: str, steps: int, **hyperparameters: object) -> tuple[float, float]:
    """(torch FLOPs per env step, env steps per second) of ``algo`` training on ``task`` with ``hyperparameters``."""
    cls = ALGORITHMS[algo]
    n_envs = cls.config_class(**hyperparameters).n_envs
    model = cls(troupe_envs.make_vec(task, n_envs, seed=0), seed=0, **hyperparameters)
    model.learn(steps)  # warm-up: buffers filled, exploration under way, updates running
    counted = model.num_timesteps
    with FlopCounterMode(display=False) as counter:
        model.learn(steps, reset_num_timesteps=False)
    flops = counter.get_total_flops() / (model.num_timesteps - counted)
    timed, start = model.num_timesteps, time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return flops, (model.num_timesteps - timed) / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="lbf/8x8-2p-3f-v0")
    parser.add_argument("--algos", nargs="+", default=["ia2c", "central_v", "ippo", "iql", "vdn", "qmix"])
    parser.add_argument("--steps", type=int, default=20_000, help="env steps of each phase: warm-up, count, timing")
    parser.add_argument("--copies", type=int, default=None, help="n_envs (default: each algorithm's own)")
    parser.add_argument("--gemm", type=int, default=1024, help="the matrix size of the core's reference rate")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.algos) - set(ALGORITHMS))
    if unknown:
        parser.error(f"unknown algorithms {unknown}; choose from {sorted(ALGORITHMS)}")
    torch.set_num_threads(1)
    peak = gemm_rate(args.gemm)
    copies = "each algorithm's n_envs" if args.copies is None else f"n_envs={args.copies}"
    print(f"{args.task}, {copies}, {args.steps:,} steps a phase, one thread; {args.gemm}^2 matrix product: ", end="")
    print(f"{peak / 1e9:.1f} GFLOP/s\n")
    print("| algorithm | torch MFLOP / env step | env steps/s | GFLOP/s reached | bound at the matrix product's rate |")
    print("|---|---|---|---|---|")
    for algo in args.algos:
        flops, rate = measure(algo, args.task, args.steps, **({} if args.copies is None else {"n_envs": args.copies}))
        if not flops:
            print(f"| {algo} | no update in {args.steps:,} steps: give more --steps | {rate:,.0f} | - | - |")
            continue
        reached = flops * rate / 1e9
        print(f"| {algo} | {flops / 1e6:.2f} | {rate:,.0f} | {reached:.1f} | {peak / flops:,.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
