"""Record reference LBF trajectories from the original ``lbforaging`` package.

Run in an environment where ``lbforaging==2.0.0`` is installed (``make bench-env``
makes one); it writes ``packages/envs/tests/data/lbf_golden.npz``, which our
tests replay to check that troupe_envs reproduces the original game exactly:
same seed -> same start, same actions -> same observations and rewards.

    .venv-bench/bin/python tools/make_lbf_golden.py
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from lbforaging.foraging import ForagingEnv

# key -> constructor arguments of the original (v3 registration defaults)
CASES = {
    "8x8-2p-3f": dict(players=2, field_size=(8, 8), max_num_food=3, sight=8, force_coop=False),
    "8x8-2p-2f-coop": dict(players=2, field_size=(8, 8), max_num_food=2, sight=8, force_coop=True),
    "8x8-3p-1f-coop": dict(players=3, field_size=(8, 8), max_num_food=1, sight=8, force_coop=True),
    "10x10-2p-8f": dict(players=2, field_size=(10, 10), max_num_food=8, sight=10, force_coop=False),
    "2s-8x8-2p-3f": dict(players=2, field_size=(8, 8), max_num_food=3, sight=2, force_coop=False),
    "2s-10x10-3p-3f": dict(players=3, field_size=(10, 10), max_num_food=3, sight=2, force_coop=False),
    "15x15-4p-5f": dict(players=4, field_size=(15, 15), max_num_food=5, sight=15, force_coop=False),
    "1s-6x6-4p-4f-pen": dict(players=4, field_size=(6, 6), max_num_food=4, sight=1, force_coop=False, penalty=0.1),
    "5x5-3p-2f-lvl3-raw": dict(
        players=3,
        field_size=(5, 5),
        max_num_food=2,
        sight=5,
        force_coop=False,
        max_player_level=3,
        normalize_reward=False,
    ),
}
SEEDS = range(12)
STEPS = 50


def record(kwargs: dict, seed: int) -> dict[str, np.ndarray]:
    base = dict(
        min_player_level=1,
        max_player_level=2,
        min_food_level=1,
        max_food_level=None,
        max_episode_steps=STEPS,
        grid_observation=False,
        penalty=0.0,
    )
    base.update(kwargs)
    env = ForagingEnv(**base)
    n = base["players"]
    # bias towards LOAD so that loading and its group rules are exercised often
    actions = np.random.default_rng(10_000 + seed).choice(6, size=(STEPS, n), p=[0.1, 0.15, 0.15, 0.15, 0.15, 0.3])
    obs, _ = env.reset(seed=seed)
    all_obs, rewards, dones = [np.stack(obs)], [], []
    for t in range(STEPS):
        obs, rew, done, _, _ = env.step(tuple(int(a) for a in actions[t]))
        all_obs.append(np.stack(obs))
        rewards.append(rew)
        dones.append(done)
        if done:
            break
    return {
        "obs": np.stack(all_obs).astype(np.float32),
        "rewards": np.array(rewards, np.float64),
        "dones": np.array(dones, bool),
        "actions": actions[: len(rewards)].astype(np.int64),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("packages/envs/tests/data/lbf_golden.npz"))
    args = parser.parse_args()
    arrays = {"cases": np.array(json.dumps({"cases": CASES, "seeds": list(SEEDS)}))}
    for key, kwargs in CASES.items():
        for seed in SEEDS:
            for name, value in record(kwargs, seed).items():
                arrays[f"{key}/{seed}/{name}"] = value
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(args.out, **arrays)
    print(f"wrote {len(arrays)} arrays to {args.out} ({args.out.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
