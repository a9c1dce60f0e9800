"""Train SB3's PPO and sb3-contrib's MaskablePPO on LBF and SMAC-lite: one policy shared by every agent.

``SB3VecEnv`` makes every agent of every copy of ``troupe_envs.make_vec`` one
SB3 env slot, so SB3's algorithms train on our tasks unchanged.  Prints each
run's mean episode return (per agent, sampling the policy) before and after
training, and the win rate on SMAC-lite.

python examples/sb3_ppo.py                               # both tasks, both algorithms
python examples/sb3_ppo.py --steps 20000 --tasks smaclite/3m-v0 --algos maskable-ppo
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy

import troupe_envs
from troupe_baselines.sb3_vec_env import SB3VecEnv

TASKS = ("lbf/8x8-2p-3f-v0", "smaclite/3m-v0")
ALGOS = ("ppo", "maskable-ppo")
HYPER = {"n_steps": 64, "batch_size": 256, "n_epochs": 4, "learning_rate": 5e-4, "ent_coef": 0.01}


def make_env(task: str, copies: int, algo: str) -> SB3VecEnv:
    # PPO ignores masks: a masked action (SMAC-lite refuses them) is played as the agent's first legal one
    masked = "first_legal" if algo == "ppo" else "env"
    return SB3VecEnv(troupe_envs.make_vec(task, copies), masked_actions=masked)


def evaluate(model: Any, env: SB3VecEnv, episodes: int, algo: str) -> tuple[float, float]:
    """Mean episode return per agent and the win rate (NaN where the task has no wins), sampling the policy."""
    wins: list[bool] = []

    def record(local: dict, _: dict) -> None:
        if local["done"] and "is_success" in local["info"]:
            wins.append(local["info"]["is_success"])

    env.seed(10_000)  # the same evaluation episodes before and after training
    if algo == "maskable-ppo":
        from sb3_contrib.common.maskable.evaluation import evaluate_policy as evaluate_masked

        mean, _ = evaluate_masked(model, env, episodes, deterministic=False, callback=record, warn=False)
    else:
        mean, _ = evaluate_policy(model, env, episodes, deterministic=False, callback=record, warn=False)
    return float(mean), float(np.mean(wins)) if wins else float("nan")


def train(task: str, algo: str, steps: int, copies: int, episodes: int, seed: int) -> dict[str, Any]:
    if algo == "maskable-ppo":
        from sb3_contrib import MaskablePPO as Algorithm
    else:
        Algorithm = PPO
    env, evaluation = make_env(task, copies, algo), make_env(task, copies, algo)
    model = Algorithm("MlpPolicy", env, seed=seed, **HYPER)
    before, won_before = evaluate(model, evaluation, episodes, algo)
    model.learn(steps)
    after, won_after = evaluate(model, evaluation, episodes, algo)
    return {
        "task": task,
        "algo": algo,
        "before": before,
        "after": after,
        "won_before": won_before,
        "won_after": won_after,
    }


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), help="troupe_envs task ids with Discrete actions")
    parser.add_argument("--algos", nargs="+", default=list(ALGOS), choices=ALGOS)
    parser.add_argument("--steps", type=int, default=200_000, help="agent steps (SB3 timesteps) per run")
    parser.add_argument("--copies", type=int, default=8, help="copies of the task stepped together")
    parser.add_argument("--eval-episodes", type=int, default=48, help="agent episodes per evaluation")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    results = []
    for task in args.tasks:
        for algo in args.algos:
            r = train(task, algo, args.steps, args.copies, args.eval_episodes, args.seed)
            won = "" if np.isnan(r["won_after"]) else f", win rate {r['won_before']:.2f} -> {r['won_after']:.2f}"
            print(f"{task} {algo}: mean return {r['before']:.3f} -> {r['after']:.3f}{won}", flush=True)
            results.append(r)
    return results


if __name__ == "__main__":
    main()
