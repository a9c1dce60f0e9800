"""Environment steps per second during training, beside EPyMARL's on the same task and machine.

Runs each algorithm with EPyMARL's shipped hyperparameters (our defaults,
except QMIX's agents, MLP there, and MADDPG's GRU config) on LBF
8x8-2p-3f with one torch thread, learning included, and prints steps/s, the
ratio to EPyMARL's figure measured on this kind of machine
(``shared/reference/algorithms.md``) and the replay buffer's memory per
episode relative to a float32 buffer (and, separately, the target-value cache's:
``common/target_cache.py``, its memory at full occupancy).

    python benchmarks/training_speed.py [--steps 30000] [--repeats 3] [--algos iql vdn qmix ia2c ...]

With ``--repeats`` each algorithm trains that many times from scratch and the
median steps/s is reported (a shared 2-core machine varies by about 10 % from
run to run).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

import troupe_envs
from troupe_baselines import ALGORITHMS

# LBF 8x8-2p-3f, 2 cores, 1 torch thread (shared/reference/algorithms.md section 2.1)
EPYMARL_STEPS_PER_SECOND = {
    "iql": 411,
    "vdn": 528,
    "qmix": 706,
    "ia2c": 1482,
    "central_v": 1320,
    "coma": 2097,
    "maddpg": 334,
    "ippo": 897,
    "mappo": 874,
}
# EPyMARL's shipped configs, as measured, so that both sides run the same networks (our QMIX defaults
# to GRU agents; our MADDPG to EPyMARL's first release, MLP actors and batch 16)
EPYMARL_CONFIG = {
    "iql": {},
    "vdn": {},
    "qmix": {"use_rnn": False, "hidden_dim": 64},
    "maddpg": {
        "use_rnn": True,
        "batch_size": 32,
        "target_update_interval": 200,
        "learning_rate": 5e-4,
        "standardise_rewards": True,
        "epsilon_start": 0.0,
        "epsilon_finish": 0.0,
    },
}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=30_000)
    parser.add_argument("--task", default="lbf/8x8-2p-3f-v0")
    parser.add_argument("--algos", nargs="+", default=list(ALGORITHMS))
    parser.add_argument("--repeats", type=int, default=1, help="runs per algorithm; the median is reported")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    print(
        "| algorithm | steps | ours steps/s | EPyMARL steps/s | ours/EPyMARL | buffer bytes/episode (vs float32) "
        "| target cache bytes/episode (hit rate) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name in args.algos:
        speeds = []
        for _ in range(args.repeats):
            model = ALGORITHMS[name](lambda: troupe_envs.make(args.task), seed=0, **EPYMARL_CONFIG.get(name, {}))
            start = time.perf_counter()
            model.learn(args.steps)
            speeds.append(model.num_timesteps / (time.perf_counter() - start))
        sps = float(np.median(speeds))
        ref = EPYMARL_STEPS_PER_SECOND.get(name)
        ratio = f"{sps / ref:.1f}x" if ref and args.task == "lbf/8x8-2p-3f-v0" else "-"
        memory = cache = "- (on-policy)"
        buf = getattr(model, "buffer", None)
        if buf is not None:
            memory = f"{buf.bytes_per_episode():,.0f} ({buf.bytes_per_episode() / buf.float32_bytes_per_episode():.0%})"
            tc = getattr(model, "target_cache", None)
            cache = "- (off)" if tc is None else f"{tc.values.nbytes / buf.capacity:,.0f} ({tc.hit_rate:.0%})"
        row = f"| {name} | {model.num_timesteps} | {sps:,.0f} | {ref or '-'} | {ratio} | {memory} | {cache} |"
        print(row, flush=True)


if __name__ == "__main__":
    main()
