"""Train QMIX on a SMAC-lite battle and report the win rate (no StarCraft II needed).

python examples/train_smaclite.py --map 3m --steps 200000
"""

from __future__ import annotations

import argparse

import torch

import troupe_envs
from troupe_baselines import QMIX
from troupe_baselines.common.callbacks import EvalCallback


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="3m", help="a SMAC-lite map: 3m, 8m, 2s3z, 3s5z, 1c3s5z, MMM2, ...")
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--eval-episodes", type=int, default=32)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    task = f"smaclite/{args.map}-v0"
    # every agent receives the team reward: average it to get SMAC's return (at most 20)
    model = QMIX(troupe_envs.make(task), seed=0, reward_scalarisation="mean", epsilon_anneal_time=args.steps // 4)
    evaluation = EvalCallback(
        troupe_envs.make(task), eval_freq=max(args.steps // 5, 1), n_eval_episodes=args.eval_episodes
    )
    model.learn(args.steps, callback=evaluation, progress_bar=True)
    result = model.evaluate(troupe_envs.make(task), n_episodes=args.eval_episodes, seed=1)
    print(f"{task}: win rate {result['win_rate']:.2f}, return {result['mean_return']:.2f} (SMAC's scale, max 20)")
    return result


if __name__ == "__main__":
    main()
