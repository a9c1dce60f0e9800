"""Trains every algorithm briefly with its networks on a device (``cuda`` by default), the envs on the CPU.

    python benchmarks/gpu_check.py                         # on a machine with a GPU
    python benchmarks/gpu_check.py --device cpu --steps 500 --algos qmix ia2c   # the same path on the CPU
    python benchmarks/gpu_check.py --seeds 4              # seed groups of 4 (stacked networks) where they stack

For each algorithm: a model on ``make_vec(task, copies)`` with ``device=...``
learns ``--steps`` env steps, then evaluates; the check fails (exit 1) when a
network is not on the device, a parameter is not finite or a step raises.  It
prints env-steps/s beside the same run on the CPU (``--no-cpu`` skips that),
which is where a GPU helps: big batches (many copies, long segments).
Without the device it says so and exits 2.
"""

from __future__ import annotations

import argparse
import sys
import time

import torch as th

import troupe_envs
from troupe_baselines import ALGORITHMS, SeedGroup
from troupe_baselines.seed_group import STACKABLE

ON_POLICY_SEGMENT = 10  # rollout_steps of the on-policy algorithms here: batches of copies x 10 steps


def train(name: str, device: str, task: str, copies: int, steps: int, seeds: int = 1) -> tuple[float, float]:
    """``(env-steps/s, mean evaluation return)``; raises AssertionError where the device path is wrong.

    With ``seeds`` > 1 an algorithm that stacks trains as a seed group of that many runs (``copies`` each):
    the speed is all runs' steps per second, and every run's networks are checked.
    """
    cls = ALGORITHMS[name]
    extra = {"rollout_steps": ON_POLICY_SEGMENT} if "rollout_steps" in cls.config_class.__dataclass_fields__ else {}
    start = time.perf_counter()
    if seeds > 1 and issubclass(cls, STACKABLE):
        group = SeedGroup(cls, troupe_envs.make_vec(task, copies * seeds), range(seeds), device=device, **extra)
        models = group.learn(steps).runs
    else:
        models = [cls(troupe_envs.make_vec(task, copies), seed=0, device=device, **extra).learn(steps)]
    speed = sum(m.num_timesteps for m in models) / (time.perf_counter() - start)
    for model in models:
        for module, state in model.get_parameters().items():
            for key, tensor in state.items():
                assert tensor.device.type == th.device(device).type, f"{name}: {module}.{key} is on {tensor.device}"
                assert th.isfinite(tensor).all(), f"{name}: {module}.{key} is not finite after training"
    result = models[-1].evaluate(troupe_envs.make(task), n_episodes=4, seed=1)
    return speed, result["mean_return"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--device", default="cuda")
    p.add_argument("--task", default="lbf/8x8-2p-3f-v0")
    p.add_argument("--copies", type=int, default=64)
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--algos", nargs="+", default=sorted(ALGORITHMS), choices=sorted(ALGORITHMS))
    p.add_argument("--no-cpu", action="store_true", help="skip the CPU run beside each")
    p.add_argument("--seeds", type=int, default=1, help="train the algorithms that stack as seed groups of N")
    args = p.parse_args(argv)
    if args.device.startswith("cuda") and not th.cuda.is_available():
        print(f"gpu_check: {args.device} is not available here (torch {th.__version__}); nothing checked")
        return 2
    th.set_num_threads(1)
    failed = 0
    print(f"| algorithm | {args.device} steps/s | cpu steps/s | {args.device} eval return |")
    print("|---|---|---|---|")
    for name in args.algos:
        try:
            speed, ret = train(name, args.device, args.task, args.copies, args.steps, args.seeds)
        except Exception as err:  # every failure is reported, the other algorithms still run
            failed += 1
            print(f"| {name} | FAILED: {type(err).__name__}: {err} | | |")
            continue
        cpu = (
            "-"
            if args.no_cpu or args.device == "cpu"
            else f"{train(name, 'cpu', args.task, args.copies, args.steps, args.seeds)[0]:,.0f}"
        )
        print(f"| {name} | {speed:,.0f} | {cpu} | {ret:.3f} |")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
