"""The main job (``make demo``): play every benchmark task with a random policy.

The benchmark tasks are the paper's and its later version's (every registered
task but the ``variant`` parameter sets).

Prints a table of task, agents, spaces, measured steps/s and mean episode
return of uniformly random legal actions, and writes one rendered frame per
task as PNG (``out/demo/<task>.png``).  Later, when the baselines exist, this
becomes a short training run.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import troupe_envs
from troupe_envs._utils.png import write_png


def play(task_id: str, seconds: float, seed: int = 0) -> dict:
    env = troupe_envs.make(task_id)
    rng = np.random.default_rng(seed)
    _, infos = env.reset(seed=seed)
    steps, returns, episode_return = 0, [], 0.0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds or not returns:
        actions = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents}
        _, rewards, _, _, infos = env.step(actions)
        episode_return += sum(rewards.values())
        steps += 1
        if not env.agents:
            returns.append(episode_return)
            episode_return = 0.0
            _obs, infos = env.reset()
    elapsed = time.perf_counter() - start
    agent = env.possible_agents[0]
    return {
        "task": task_id,
        "agents": len(env.possible_agents),
        "obs": "x".join(map(str, env.observation_space(agent).shape)),
        "actions": env.action_space(agent).n,
        "state": "x".join(map(str, env.state_space.shape)),
        "steps/s": steps / elapsed,
        "episodes": len(returns),
        "return": float(np.mean(returns)),
    }


def snapshot(task_id: str, out: Path, seed: int = 0) -> Path:
    env = troupe_envs.make(task_id, render_mode="rgb_array")
    rng = np.random.default_rng(seed)
    _, infos = env.reset(seed=seed)
    for _ in range(5):
        env.step({a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents})
    return write_png(out / f"{task_id.replace('/', '_')}.png", env.render())


def benchmark_tasks() -> list[str]:
    return [t for t in troupe_envs.tasks() if "variant" not in troupe_envs.spec(t).tags]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/demo"), help="folder for the PNG frames")
    parser.add_argument("--seconds", type=float, default=0.5, help="random play per task")
    args = parser.parse_args(argv)
    print(f"troupe-envs {troupe_envs.__version__}: random policy on {len(benchmark_tasks())} tasks\n")
    print("| task | agents | obs | actions | state | steps/s | episodes | mean team return |")
    print("|---|---|---|---|---|---|---|---|")
    for task_id in benchmark_tasks():
        row = play(task_id, args.seconds)
        snapshot(task_id, args.out)
        print(
            f"| {row['task']} | {row['agents']} | {row['obs']} | {row['actions']} | {row['state']} "
            f"| {row['steps/s']:,.0f} | {row['episodes']} | {row['return']:.3f} |",
            flush=True,
        )
    print(f"\nframes written to {args.out}/")


if __name__ == "__main__":
    main()
