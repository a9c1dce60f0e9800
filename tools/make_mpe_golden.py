"""Record observations and reward terms of mpe2 at many states, for our formula tests.

Run where ``mpe2`` is installed (``make bench-env`` or any side environment);
writes ``packages/envs/tests/data/mpe_golden.npz``.  For each scenario and
seed it plays random actions for a few steps and stores, at every state, the
entities' positions and velocities, the agents' communication, the goal
landmark, mpe2's observation of every agent and mpe2's per-agent reward
terms.  ``rules="mpe2"`` replays these episodes step for step; the original
rules (the default) integrate in another order, so for them only the state ->
observation and state -> reward maps are compared (``tests/test_mpe_rules.py``).

    .venv-bench/bin/python tools/make_mpe_golden.py
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from mpe2 import simple_adversary_v3, simple_speaker_listener_v4, simple_spread_v3, simple_tag_v3

SCENARIOS = {
    "speaker_listener": simple_speaker_listener_v4,
    "spread": simple_spread_v3,
    "adversary": simple_adversary_v3,
    "predator_prey": simple_tag_v3,
}
SEEDS = range(8)
STEPS = 25


def goal_index(world, name: str) -> int:
    if name == "speaker_listener":
        return world.landmarks.index(world.agents[0].goal_b)
    if name == "adversary":
        return world.landmarks.index(world.agents[0].goal_a)
    return -1


def snapshot(raw, name: str) -> dict[str, np.ndarray]:
    world, scenario = raw.world, raw.scenario
    entities = world.agents + world.landmarks
    terms = [scenario.reward(agent, world) for agent in world.agents]
    if name == "spread":  # mpe2 splits the original reward: global cover term and local collisions
        terms = [(float(scenario.global_reward(world)), float(t)) for t in terms]
    else:
        terms = [(float(t), 0.0) for t in terms]
    return {
        "pos": np.array([e.state.p_pos for e in entities]),
        "vel": np.array([e.state.p_vel for e in entities]),
        "comm": np.array([a.state.c for a in world.agents]),
        "goal": np.array(goal_index(world, name)),
        "obs": np.concatenate([scenario.observation(a, world).astype(np.float32) for a in world.agents]),
        "reward_terms": np.array(terms),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("packages/envs/tests/data/mpe_golden.npz"))
    args = parser.parse_args()
    arrays: dict[str, np.ndarray] = {}
    counts = {}
    for name, module in SCENARIOS.items():
        records = []
        for seed in SEEDS:
            env = module.parallel_env(max_cycles=STEPS)
            env.reset(seed=seed)
            raw = env.unwrapped
            rng = np.random.default_rng(seed)
            records.append(snapshot(raw, name))
            for _ in range(STEPS - 1):
                env.step({a: int(rng.integers(env.action_space(a).n)) for a in env.agents})
                records.append(snapshot(raw, name))
        for key in records[0]:
            arrays[f"{name}/{key}"] = np.stack([r[key] for r in records])
        counts[name] = len(records)
    arrays["meta"] = np.array(json.dumps(counts))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(args.out, **arrays)
    print(f"wrote {sum(counts.values())} states to {args.out} ({args.out.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
