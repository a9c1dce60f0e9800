"""Many seeds in one process: a seed group's aggregate env-steps/s beside that many separate processes.

    python benchmarks/seed_groups.py [--tasks lbf/8x8-2p-3f-v0] [--algos ia2c qmix] [--seeds 10]
        [--steps 20000] [--rounds 2] [--group-threads 1 2]

For each (task, algorithm), ``--seeds`` runs of ``--steps`` env steps each, learning included,
with the algorithm's defaults on ``make_vec`` (``n_envs`` copies per run: 10 on-policy, 1
off-policy), trained two ways on this machine's cores:

* **separate**: one process per seed, all started at once (what a study's process pool or a
  shell loop does), one torch and one BLAS thread each;
* **group**: one process training every seed as a :class:`~troupe_baselines.SeedGroup`,
  with each of ``--group-threads`` torch/BLAS threads.

Each side's figure is the seeds' env steps together over the wall time from the first start
to the last finish, process start-up and imports included.  Rounds alternate which side goes
first; the table gives each side's median round and the ratio to the separate processes.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

THREADS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


def _worker(algo: str, task: str, seeds: list[int], steps: int, threads: int) -> None:
    """Train ``seeds`` (one: a run alone; several: a seed group); print the env steps trained as JSON."""
    import torch as th

    import troupe_envs
    from troupe_baselines import ALGORITHMS, SeedGroup

    th.set_num_threads(threads)
    cls = ALGORITHMS[algo]
    n_envs = cls.config_class().n_envs
    if len(seeds) == 1:
        model = cls(troupe_envs.make_vec(task, n_envs), seed=seeds[0], n_threads=threads).learn(steps)
        print(json.dumps({"steps": model.num_timesteps}))
        return
    group = SeedGroup(cls, troupe_envs.make_vec(task, n_envs * len(seeds)), seeds, n_threads=threads)
    group.learn(steps)
    print(json.dumps({"steps": sum(run.num_timesteps for run in group.runs)}))


def _launch(algo: str, task: str, seeds: list[int], steps: int, threads: int) -> subprocess.Popen:
    env = {**os.environ, **dict.fromkeys(THREADS, str(threads))}
    argv = [sys.executable, __file__, "--worker", algo, task, ",".join(map(str, seeds)), str(steps), str(threads)]
    return subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, text=True)


def _wait(processes: list[subprocess.Popen]) -> int:
    steps = 0
    for p in processes:
        out, _ = p.communicate()
        if p.returncode:
            raise RuntimeError(f"a benchmark process failed ({p.args})")
        steps += json.loads(out.strip().splitlines()[-1])["steps"]
    return steps


def separate(algo: str, task: str, n_seeds: int, steps: int) -> float:
    """Aggregate env-steps/s of one process per seed, all at once."""
    start = time.perf_counter()
    total = _wait([_launch(algo, task, [s], steps, 1) for s in range(n_seeds)])
    return total / (time.perf_counter() - start)


def group(algo: str, task: str, n_seeds: int, steps: int, threads: int) -> float:
    """Aggregate env-steps/s of one process training every seed as a seed group."""
    start = time.perf_counter()
    total = _wait([_launch(algo, task, list(range(n_seeds)), steps, threads)])
    return total / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--worker":
        algo, task, seeds, steps, threads = argv[1:]
        _worker(algo, task, [int(s) for s in seeds.split(",")], int(steps), int(threads))
        return
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tasks", nargs="+", default=["lbf/8x8-2p-3f-v0"])
    p.add_argument("--algos", nargs="+", default=["ia2c", "qmix"])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--steps", type=int, default=20_000, help="env steps per seed")
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--group-threads", nargs="+", type=int, default=[1, 2])
    args = p.parse_args(argv)
    print(f"{os.cpu_count()} cores, load average before: {os.getloadavg()[0]:.1f}")
    sides = ["separate", *(f"group-{t}" for t in args.group_threads)]
    heads = " | ".join([f"{args.seeds} processes", *(f"group, {t} thread(s)" for t in args.group_threads)])
    print(f"| task | algorithm | {heads} | best group / separate |")
    print("|---|---|" + "---|" * (len(sides) + 1))
    for task in args.tasks:
        for algo in args.algos:
            runs: dict[str, list[float]] = {side: [] for side in sides}
            for r in range(args.rounds):
                for side in sides if r % 2 == 0 else sides[::-1]:
                    if side == "separate":
                        runs[side].append(separate(algo, task, args.seeds, args.steps))
                    else:
                        threads = int(side.split("-")[1])
                        runs[side].append(group(algo, task, args.seeds, args.steps, threads))
            medians = {side: statistics.median(v) for side, v in runs.items()}
            cells = " | ".join(f"{medians[side]:,.0f}" for side in sides)
            best = max(medians[side] for side in sides[1:]) / medians["separate"]
            print(f"| `{task}` | {algo} | {cells} | {best:.1f}x |", flush=True)


if __name__ == "__main__":
    main()
