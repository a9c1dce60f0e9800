"""Training env-steps/s on ``troupe_envs.make_vec`` beside today's path of single envs, side by side.

    python benchmarks/vector_training.py [--tasks lbf/8x8-2p-3f-v0 rware/tiny-4ag-v0] [--algos ia2c qmix]
        [--copies 10 64 256] [--steps 20000] [--rounds 2]

For each (task, algorithm) the same model (the algorithm's defaults; the on-policy ones with
``rollout_steps`` from ``--rollout-steps``) trains ``--steps`` env steps from scratch, learning
included, on the single-env path (``n_envs`` factories of ``troupe_envs.make``: 10 for the
on-policy defaults, 1 for the off-policy ones) and on ``make_vec`` with each ``--copies``; rounds
alternate the order, and the table gives each setting's median round and its ratio to the
single-env path.  One process, one torch and one BLAS thread.  With as many copies as single
envs, both paths train to the same numbers (tests/test_vector_training.py), so the ratio is the
speed of collection alone; more copies also mean bigger batches per update (on-policy) or more
episodes per collection (off-policy, one update per ``train_every`` episodes either way).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

for _name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import torch as th  # noqa: E402

import troupe_envs  # noqa: E402
from troupe_baselines import ALGORITHMS  # noqa: E402


def speed(algo: str, task: str, copies: int | None, steps: int, rollout_steps: int | None) -> float:
    """Env-steps/s of one run: ``copies`` None is the single-env path."""
    cls = ALGORITHMS[algo]
    extra = {}
    if "rollout_steps" in cls.config_class.__dataclass_fields__ and rollout_steps:
        extra["rollout_steps"] = rollout_steps
    if copies is None:
        n = cls.config_class().n_envs
        model = cls([lambda: troupe_envs.make(task)] * n, seed=0, n_envs=n, **extra)
    else:
        model = cls(troupe_envs.make_vec(task, copies), seed=0, **extra)
    start = time.perf_counter()
    model.learn(steps)
    return model.num_timesteps / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tasks", nargs="+", default=["lbf/8x8-2p-3f-v0", "rware/tiny-4ag-v0"])
    p.add_argument("--algos", nargs="+", default=["ia2c", "ippo", "qmix", "vdn"], choices=sorted(ALGORITHMS))
    p.add_argument("--copies", nargs="+", type=int, default=[10, 64, 256])
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--rollout-steps", type=int, default=None, help="on-policy segments (default: whole episodes)")
    args = p.parse_args(argv)
    th.set_num_threads(1)
    settings: list[int | None] = [None, *args.copies]
    header = " | ".join(["single envs", *(f"make_vec {c}" for c in args.copies)])
    print(f"load average before: {os.getloadavg()[0]:.1f}")
    print(f"| task | algorithm | {header} | best / single |")
    print("|---|---|" + "---|" * (len(settings) + 1))
    for task in args.tasks:
        for algo in args.algos:
            runs: dict[int | None, list[float]] = {s: [] for s in settings}
            for r in range(args.rounds):
                for s in settings if r % 2 == 0 else settings[::-1]:
                    runs[s].append(speed(algo, task, s, args.steps, args.rollout_steps))
            medians = {s: statistics.median(v) for s, v in runs.items()}
            cells = " | ".join(f"{medians[s]:,.0f}" for s in settings)
            best = max(medians[c] for c in args.copies) / medians[None]
            print(f"| `{task}` | {algo} | {cells} | {best:.1f}x |", flush=True)


if __name__ == "__main__":
    main()
