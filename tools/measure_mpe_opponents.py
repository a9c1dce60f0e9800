"""Measure the pretrained MPE opponents: the learning team's return against each, over seeded episodes.

For ``mpe/predator-prey-pt-v0`` the predators are random, scripted chasers
(each moves straight at the prey) or the paper's own trained predators (from
the same EPyMARL file as the prey); for ``mpe/adversary-pt-v0`` the good agents
are random, scripted (one holds the goal, the other the other landmark) or the
paper's trained good agents.  Each team plays against our prey/adversary
(``opponent="troupe"``) and the paper's (``"paper"``).  The team's return is the
sum of its agents' episode returns; mean +- its standard error.

    .venv/bin/python tools/measure_mpe_opponents.py --episodes 500
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import troupe_envs
from troupe_envs.mpe.pretrained import PretrainedPolicy
from troupe_envs.mpe.pretrained.play import chaser, landmark_guard, team_returns

DATA = Path(__file__).resolve().parents[1] / "packages/envs/tests/data/epymarl"
PREDATORS = [f"adversary_{i}" for i in range(3)]
GOOD = ["agent_0", "agent_1"]


def teams() -> dict[str, dict[str, dict]]:
    """Per task, the teams to measure (each a dict from agent to policy, None for random)."""
    return {
        "mpe/predator-prey-pt-v0": {
            "random": dict.fromkeys(PREDATORS),
            "scripted chaser": {a: chaser() for a in PREDATORS},
            "the paper's predators": {a: PretrainedPolicy(DATA / f"predator_{i}.npz") for i, a in enumerate(PREDATORS)},
        },
        "mpe/adversary-pt-v0": {
            "random": dict.fromkeys(GOOD),
            "scripted guards": {a: landmark_guard(i) for i, a in enumerate(GOOD)},
            "the paper's good agents": {a: PretrainedPolicy(DATA / f"good_{i}.npz") for i, a in enumerate(GOOD)},
        },
    }


def measure(episodes: int, seed: int = 0) -> dict[str, dict[str, dict[str, tuple[float, float]]]]:
    """``{task: {team: {opponent: (mean, standard error)}}}``."""
    out: dict = {}
    for task, by_team in teams().items():
        out[task] = {}
        for name, team in by_team.items():
            out[task][name] = {}
            for opponent in ("troupe", "paper"):
                returns = team_returns(troupe_envs.make(task, opponent=opponent), team, episodes, seed)
                error = returns.std(ddof=1) / np.sqrt(episodes)
                out[task][name][opponent] = (round(float(returns.mean()), 2), round(float(error), 2))
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")
    args = parser.parse_args(argv)
    result = measure(args.episodes, args.seed)
    if args.json:
        print(json.dumps(result, indent=1))
        return
    for task, by_team in result.items():
        print(f"\n{task} ({args.episodes} episodes, seeds {args.seed}..): the team's return")
        print("| team | vs our opponent (`troupe`) | vs the paper's (`paper`, default) |\n|---|---|---|")
        for name, scores in by_team.items():
            cells = [f"{m:.2f} +- {e:.2f}" for m, e in (scores["troupe"], scores["paper"])]
            print(f"| {name} | {cells[0]} | {cells[1]} |")


if __name__ == "__main__":
    main()
