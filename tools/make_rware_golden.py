"""Record reference trajectories from the original ``rware`` package (2.0.0).

Run where ``rware==2.0.0`` is installed (``make golden`` does); writes
``packages/envs/tests/data/rware_golden.npz``, which our tests replay: same
seed -> same start and requests, same actions -> same observations and rewards.

    .venv-bench/bin/python tools/make_rware_golden.py
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from rware.warehouse import ObservationType, RewardType, Warehouse

LAYOUT = """
x.x.x
.....
x.g.x
"""
# key -> our parameters; the original's are derived from them
CASES = {
    "tiny-2ag": dict(n_agents=2, shelf_rows=1, shelf_columns=3, request_queue_size=2),
    "tiny-4ag": dict(n_agents=4, shelf_rows=1, shelf_columns=3, request_queue_size=4),
    "small-4ag": dict(n_agents=4, shelf_rows=2, shelf_columns=3, request_queue_size=4),
    "tiny-6ag-easy-global": dict(
        n_agents=6, shelf_rows=1, shelf_columns=3, request_queue_size=12, reward_type="global"
    ),
    "tiny-3ag-two-stage-2s": dict(
        n_agents=3, shelf_rows=1, shelf_columns=3, request_queue_size=3, reward_type="two_stage", sensor_range=2
    ),
    "medium-8ag-msg": dict(n_agents=8, shelf_rows=2, shelf_columns=5, request_queue_size=4, msg_bits=2),
    "layout-3ag": dict(n_agents=3, layout=LAYOUT, request_queue_size=2),
    "tiny-2ag-image": dict(n_agents=2, shelf_rows=1, shelf_columns=3, request_queue_size=2, observation_type="image"),
    "tiny-3ag-image-north": dict(
        n_agents=3,
        shelf_rows=1,
        shelf_columns=3,
        request_queue_size=3,
        observation_type="image",
        image_observation_directional=False,
    ),
    "tiny-2ag-imagedict-norm": dict(
        n_agents=2,
        shelf_rows=1,
        shelf_columns=3,
        request_queue_size=2,
        observation_type="image_dict",
        normalised_coordinates=True,
    ),
}
SEEDS = range(6)
STEPS = 300
REWARDS = {"individual": RewardType.INDIVIDUAL, "global": RewardType.GLOBAL, "two_stage": RewardType.TWO_STAGE}
OBSERVATIONS = {
    "flattened": ObservationType.FLATTENED,
    "image": ObservationType.IMAGE,
    "image_dict": ObservationType.IMAGE_DICT,
}


def anchor(params: dict) -> Warehouse:
    return Warehouse(
        shelf_columns=params.get("shelf_columns", 3),
        column_height=8,
        shelf_rows=params.get("shelf_rows", 1),
        n_agents=params["n_agents"],
        msg_bits=params.get("msg_bits", 0),
        sensor_range=params.get("sensor_range", 1),
        request_queue_size=params["request_queue_size"],
        max_inactivity_steps=None,
        max_steps=STEPS,
        reward_type=REWARDS[params.get("reward_type", "individual")],
        layout=params.get("layout"),
        observation_type=OBSERVATIONS[params.get("observation_type", "flattened")],
        image_observation_directional=params.get("image_observation_directional", True),
        normalised_coordinates=params.get("normalised_coordinates", False),
    )


def flat(obs) -> np.ndarray:
    if isinstance(obs, dict):
        return np.concatenate([np.asarray(obs["image"], np.float32).ravel(), np.asarray(obs["features"], np.float32)])
    return np.asarray(obs, np.float32).ravel()


def record(params: dict, seed: int) -> dict[str, np.ndarray]:
    env = anchor(params)
    n, bits = params["n_agents"], params.get("msg_bits", 0)
    rng = np.random.default_rng(20_000 + seed)
    # mostly forward and load/unload, so that robots meet, carry and deliver
    moves = rng.choice(5, size=(STEPS, n), p=[0.05, 0.5, 0.15, 0.15, 0.15])
    messages = rng.integers(0, 2, size=(STEPS, n, bits))
    obs, _ = env.reset(seed=seed)
    all_obs, rewards = [np.stack([flat(o) for o in obs])], []
    for t in range(STEPS):
        joint = (
            [int(m) for m in moves[t]] if not bits else [[int(moves[t, i]), *messages[t, i].tolist()] for i in range(n)]
        )
        obs, rew, done, _, _ = env.step(joint)
        all_obs.append(np.stack([flat(o) for o in obs]))
        rewards.append(rew)
        if done:
            break
    return {
        "obs": np.stack(all_obs).astype(np.float32),
        "rewards": np.array(rewards, np.float64),
        "moves": moves[: len(rewards)].astype(np.int64),
        "messages": messages[: len(rewards)].astype(np.int64),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("packages/envs/tests/data/rware_golden.npz"))
    args = parser.parse_args()
    arrays = {"cases": np.array(json.dumps({"cases": CASES, "seeds": list(SEEDS), "steps": STEPS}))}
    deliveries = 0.0
    for key, params in CASES.items():
        for seed in SEEDS:
            for name, value in record(params, seed).items():
                arrays[f"{key}/{seed}/{name}"] = value
            deliveries += arrays[f"{key}/{seed}/rewards"].sum()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(args.out, **arrays)
    print(
        f"wrote {len(arrays)} arrays to {args.out} ({args.out.stat().st_size / 1024:.0f} KiB); reward mass {deliveries}"
    )


if __name__ == "__main__":
    main()
