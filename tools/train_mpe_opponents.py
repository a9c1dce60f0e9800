"""Remake the pretrained MPE opponents shipped in troupe_envs (the adversary and the prey).

As the paper's appendix A.1: MADDPG trains every agent of ``mpe/adversary-v0``
(and of ``mpe/predator-prey-v0``) for 25000 episodes, each agent on its own
reward; the opponent's actor (the adversary, the prey) is then written as a
small numpy file that troupe_envs runs without torch.

    python tools/train_mpe_opponents.py                      # both, 25000 episodes, seed 0
    python tools/train_mpe_opponents.py --task adversary --episodes 2000
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

import troupe_envs
from troupe_baselines import MADDPG
from troupe_envs.mpe.pretrained import PretrainedPolicy, write_policy

OUT = Path(__file__).resolve().parents[1] / "packages/envs/src/troupe_envs/mpe/pretrained"
OPPONENTS = {"adversary": ("mpe/adversary-v0", "adversary_0"), "predator_prey": ("mpe/predator-prey-v0", "agent_0")}
HYPERPARAMETERS = {
    "common_reward": False,  # general-sum: each agent's critic learns its own reward
    "share_parameters": False,  # one actor per agent, so the opponent's can be cut out
    "use_rnn": False,  # a feed-forward actor runs in numpy from the current observation alone
    "hidden_dim": 64,
    "standardise_rewards": False,
    "buffer_size": 20_000,
    # the MADDPG defaults of the session that made the shipped weights (the defaults changed since)
    "learning_rate": 5e-4,
    "batch_size": 32,
    "target_update_interval": 200,
    "epsilon_start": 0.0,
    "epsilon_finish": 0.0,
}


def team_returns(env_id: str, policy, agent: str, episodes: int = 200, seed: int = 777) -> dict[str, float]:
    """Mean return of the opponent and of the other agents (random) with ``policy`` playing the opponent."""
    env = troupe_envs.make(env_id)
    rng = np.random.default_rng(seed)
    mine, theirs = [], []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        a, b = 0.0, 0.0
        while env.agents:
            actions = {x: int(rng.integers(env.action_space(x).n)) for x in env.agents}
            if policy is not None:
                actions[agent] = policy(obs[agent])
            obs, rewards, *_ = env.step(actions)
            a += rewards[agent]
            b += sum(r for x, r in rewards.items() if x != agent)
        mine.append(a)
        theirs.append(b)
    return {"opponent": float(np.mean(mine)), "others": float(np.mean(theirs))}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=sorted(OPPONENTS), nargs="+", default=sorted(OPPONENTS))
    parser.add_argument("--episodes", type=int, default=25_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    for task in args.task:
        env_id, agent = OPPONENTS[task]
        env = troupe_envs.make(env_id)
        model = MADDPG(env, seed=args.seed, **HYPERPARAMETERS)
        start = time.perf_counter()
        model.learn(args.episodes * env.max_cycles, progress_bar=False)
        wall = time.perf_counter() - start
        k = model.spaces.agents.index(agent)
        obs_dim = env.observation_space(agent).shape[0]
        net = model.policy
        layers = [
            (net.fc1[k].weight.detach().numpy()[:, :obs_dim], net.fc1[k].bias.detach().numpy()),
            (net.core[k].weight.detach().numpy(), net.core[k].bias.detach().numpy()),
            (
                net.fc2[k].weight.detach().numpy()[: env.action_space(agent).n],
                net.fc2[k].bias.detach().numpy()[: env.action_space(agent).n],
            ),
        ]
        info = {
            "task": env_id,
            "agent": agent,
            "algorithm": "MADDPG (troupe_baselines), every agent trained on its own reward",
            "episodes": args.episodes,
            "steps": model.num_timesteps,
            "seed": args.seed,
            "hyperparameters": HYPERPARAMETERS,
            "train_seconds": round(wall),
        }
        path = write_policy(args.out / f"{task}_troupe.npz", layers, info)
        policy = PretrainedPolicy(path)
        info["scores"] = {
            "pretrained": team_returns(env_id, policy, agent),
            "random": team_returns(env_id, None, agent),
        }
        write_policy(path, layers, info)
        print(json.dumps(info, indent=1), flush=True)


if __name__ == "__main__":
    main()
