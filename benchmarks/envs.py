"""Environment throughput: troupe_envs beside the anchor packages, side by side.

For every registered task this plays random legal actions in one process
(episode resets inside the timed loop) and prints steps/s for ours and, when
the anchor package is installed (``lbforaging``, ``rware``, ``mpe2``; ``smaclite``
from its git repository), for the anchor driven through its own API, with the
ratio ours/anchor; a missing anchor is reported as missing.  Ours and the anchor are
timed in alternation, several rounds each, so machine load hits both alike;
the table reports the median round.

    make bench                       # creates .venv-bench with the anchors
    python benchmarks/envs.py --tasks 'lbf/.*' --seconds 1 --repeats 5
    python benchmarks/envs.py --vector --tasks 'lbf/.*'   # the vector envs at num_envs 1, 16, 256, 4096

``--vector`` times the vectorised tasks' vector envs (``troupe_envs.make_vec``)
beside the anchor and our single env, in the same alternating rounds: random
legal actions for every copy, auto-resets included, env-steps per second
counted per copy; and the memory the vector env's arrays take (tracemalloc's
peak while building it, resetting it and stepping it 20 times).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import time
import tracemalloc
from collections.abc import Callable

# one core, BLAS included (SMAC-lite's pair offsets are a matrix product), as the training benchmarks
for _name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import numpy as np  # noqa: E402

import troupe_envs  # noqa: E402


class Sampler:
    """Uniform random (masked) discrete actions from pre-drawn blocks, ~1 us each."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.block = self.rng.integers(0, 2**31 - 1, size=1 << 16)
        self.i = 0
        self.legal: dict[bytes, np.ndarray] = {}

    def __call__(self, n: int, mask: np.ndarray | None = None) -> int:
        if self.i >= len(self.block):
            self.block = self.rng.integers(0, 2**31 - 1, size=1 << 16)
            self.i = 0
        r = int(self.block[self.i])
        self.i += 1
        if mask is None:
            return r % n
        key = mask.tobytes()
        legal = self.legal.get(key)
        if legal is None:
            legal = self.legal[key] = np.flatnonzero(mask).tolist()
        return legal[r % len(legal)]


def time_ours(task_id: str, seconds: float) -> float:
    return time_parallel(troupe_envs.make(task_id), seconds)


def time_parallel(env, seconds: float) -> float:
    """Any PettingZoo ParallelEnv with discrete actions (masks taken from infos when present)."""
    sample = Sampler(0)
    n_actions = {a: int(env.action_space(a).n) for a in env.possible_agents}
    infos = env.reset(seed=0)[1]
    steps = 0
    t0 = time.perf_counter()
    deadline = t0 + seconds
    while True:
        for _ in range(64):
            actions = {a: sample(n_actions[a], infos[a].get("action_mask")) for a in env.agents}
            infos = env.step(actions)[4]
            steps += 1
            if not env.agents:
                infos = env.reset()[1]
        now = time.perf_counter()
        if now >= deadline:
            return steps / (now - t0)


def time_vector(task_id: str, num_envs: int, seconds: float) -> float:
    """Env-steps per second (per copy) of ``make_vec(task_id, num_envs)`` under random legal actions."""
    vec = troupe_envs.make_vec(task_id, num_envs, seed=0)
    _, infos = vec.reset()
    rng = np.random.default_rng(0)
    keys = rng.random((8, *infos["action_mask"].shape), dtype=np.float32)  # uniform keys, reused in turn
    steps = 0
    t0 = time.perf_counter()
    deadline = t0 + seconds
    while True:
        for k in range(8):
            # the largest key among the legal actions: a uniform legal action per agent
            infos = vec.step((keys[k] * infos["action_mask"]).argmax(axis=2))[4]
        steps += 8 * num_envs
        now = time.perf_counter()
        if now >= deadline:
            return steps / (now - t0)


def vector_memory(task_id: str, num_envs: int) -> int:
    """Peak bytes allocated while building ``make_vec(task_id, num_envs)``, resetting it and stepping it."""
    tracemalloc.start()
    vec = troupe_envs.make_vec(task_id, num_envs, seed=0)
    _, infos = vec.reset()
    for _ in range(20):
        infos = vec.step(infos["action_mask"].argmax(axis=2))[4]
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def _lbforaging_factory(task_id: str) -> Callable[[], object] | None:
    try:
        from lbforaging.foraging import ForagingEnv
    except ImportError:
        return None
    p = troupe_envs.spec(task_id).kwargs
    size = p["field_size"]

    def build():
        return ForagingEnv(
            players=p["players"],
            min_player_level=1,
            max_player_level=2,
            min_food_level=1,
            max_food_level=None,
            field_size=(size, size),
            max_num_food=p["max_num_food"],
            sight=p["sight"],
            max_episode_steps=p["max_cycles"],
            force_coop=p["force_coop"],
            grid_observation=False,
            penalty=0.0,
        )

    return build


def _mpe2_factory(task_id: str) -> Callable[[], object] | None:
    try:
        import mpe2
    except ImportError:
        return None
    # the -pt tasks beside mpe2's plain scenario (it has no pretrained opponent: all its agents act at random)
    module = {
        "mpe/speaker-listener-v0": "simple_speaker_listener_v4",
        "mpe/spread-v0": "simple_spread_v3",
        "mpe/adversary-v0": "simple_adversary_v3",
        "mpe/adversary-pt-v0": "simple_adversary_v3",
        "mpe/predator-prey-v0": "simple_tag_v3",
        "mpe/predator-prey-pt-v0": "simple_tag_v3",
    }.get(task_id)
    if module is None:
        return None
    import importlib

    maker = importlib.import_module(f"mpe2.{module}").parallel_env
    del mpe2
    return lambda: maker(max_cycles=25)


def _rware_factory(task_id: str) -> Callable[[], object] | None:
    try:
        from rware.warehouse import RewardType, Warehouse
    except ImportError:
        return None
    p = troupe_envs.spec(task_id).kwargs

    def build():
        return Warehouse(
            shelf_columns=p["shelf_columns"],
            column_height=p["column_height"],
            shelf_rows=p["shelf_rows"],
            n_agents=p["n_agents"],
            msg_bits=0,
            sensor_range=1,
            request_queue_size=p["request_queue_size"],
            max_inactivity_steps=None,
            max_steps=p["max_cycles"],
            reward_type=RewardType.INDIVIDUAL,
        )

    return build


# smaclite ships no 3m / 8m / 1c3s5z preset: those get a map file in its own format, laid out as its
# presets are (groups at x=9 and x=23, y=16, attack point at the allies' spawn)
SMACLITE_OWN_MAPS = {
    "3m": ({"MARINE": 3}, False, {}),
    "8m": ({"MARINE": 8}, False, {}),
    "1c3s5z": ({"COLOSSUS": 1, "STALKER": 3, "ZEALOT": 5}, True, {"COLOSSUS": 0, "STALKER": 1, "ZEALOT": 2}),
}


def _smaclite_factory(task_id: str, cpp: bool = False) -> Callable[[], object] | None:
    """SMAClite (uoe-agents/smaclite, not on PyPI) when installed; its env has no time limit of its own.  ``cpp``:
    with its C++ collision library (SMAClite-Python-RVO2) instead of its numpy port of it."""
    try:
        import gymnasium as gym
        import smaclite  # noqa: F401

        if cpp:
            import rvo2  # noqa: F401
    except ImportError:
        return None
    name = task_id.split("/", 1)[1].rsplit("-v", 1)[0]
    kwargs = dict(seed=0, disable_env_checker=True, render_mode=None, use_cpp_rvo2=cpp)
    if name in SMACLITE_OWN_MAPS:
        import os
        import tempfile

        units, shields, ids = SMACLITE_OWN_MAPS[name]
        n = sum(units.values())
        spec = {
            "name": name,
            "num_allied_units": n,
            "num_enemy_units": n,
            "groups": [
                {"x": 9, "y": 16, "faction": "ALLY", "units": units},
                {"x": 23, "y": 16, "faction": "ENEMY", "units": units},
            ],
            "attack_point": [9, 16],
            "terrain_preset": "SIMPLE",
            "num_unit_types": len(units),
            "ally_has_shields": shields,
            "enemy_has_shields": shields,
            **({"unit_type_ids": ids} if ids else {}),
        }
        path = os.path.join(tempfile.gettempdir(), f"troupe_bench_smaclite_{name}.json")
        with open(path, "w") as fh:
            json.dump(spec, fh)
        return lambda: gym.make("smaclite/custom-v0", map_file=path, **kwargs).unwrapped
    return lambda: gym.make(f"smaclite/{name}-v0", **kwargs).unwrapped


def _time_smaclite(env, seconds: float, limit: int) -> float:
    """SMAClite through its own list API: Python-int legal actions from ``get_avail_actions()``."""
    sample = Sampler(0)
    env.reset(seed=0)
    steps = t = 0
    t0 = time.perf_counter()
    deadline = t0 + seconds
    while True:
        for _ in range(16):
            masks = env.get_avail_actions()
            _, _, done, _, _ = env.step([sample(len(m), np.asarray(m)) for m in masks])
            steps += 1
            t += 1
            if done or t >= limit:
                env.reset()
                t = 0
        now = time.perf_counter()
        if now >= deadline:
            return steps / (now - t0)


ANCHORS = {
    "lbf": ("lbforaging", _lbforaging_factory),
    "mpe": ("mpe2", _mpe2_factory),
    "rware": ("rware", _rware_factory),
    "smaclite": ("smaclite", _smaclite_factory),
}
PARALLEL_ANCHORS = {"mpe2"}  # PettingZoo-native anchors, timed through the same loop as ours


def time_anchor(name: str, build: Callable[[], object], seconds: float) -> float:
    """The anchor through its own API: PettingZoo for mpe2, gym tuples (no shim) for the others."""
    env = build()
    if name in PARALLEL_ANCHORS:
        return time_parallel(env, seconds)
    if name.startswith("smaclite"):
        return _time_smaclite(env, seconds, getattr(build, "limit", 10**9))
    n = len(env.action_space)
    sizes = [int(s.n) for s in env.action_space]
    sample = Sampler(0)
    env.reset(seed=0)
    steps = 0
    t0 = time.perf_counter()
    deadline = t0 + seconds
    while True:
        for _ in range(64):
            _, _, done, truncated, _ = env.step(tuple(sample(sizes[i]) for i in range(n)))
            steps += 1
            if done or truncated:
                env.reset()
        now = time.perf_counter()
        if now >= deadline:
            return steps / (now - t0)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=".*", help="regex over task ids")
    parser.add_argument("--variants", action="store_true", help="also time the tasks tagged 'variant'")
    parser.add_argument("--seconds", type=float, default=1.0, help="length of one timed round")
    parser.add_argument("--repeats", type=int, default=5, help="rounds per implementation")
    parser.add_argument("--vector", action="store_true", help="time the vector envs (the vectorised tasks only)")
    parser.add_argument("--num-envs", default="1,16,256,4096", help="the vector envs' sizes, comma-separated")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    parser.add_argument(
        "--smaclite-cpp", action="store_true", help="time SMAClite with its C++ collision library (its RVO2 fork)"
    )
    args = parser.parse_args(argv)
    task_ids = [
        t
        for t in troupe_envs.tasks()
        if re.fullmatch(args.tasks, t)
        and (args.variants or "variant" not in troupe_envs.spec(t).tags)
        and (not args.vector or troupe_envs.spec(t).vectorised)
    ]
    rows = (vector_table if args.vector else single_table)(task_ids, args)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


def _anchor(task_id: str, smaclite_cpp: bool = False) -> tuple[str | None, Callable[[], object] | None]:
    family = troupe_envs.spec(task_id).family
    anchor_name, factory = ANCHORS.get(family, (None, lambda _t: None))
    build = factory(task_id) if anchor_name else None
    if family == "smaclite" and smaclite_cpp:
        anchor_name, build = "smaclite-cpp", _smaclite_factory(task_id, cpp=True)
    if build is not None and family == "smaclite":
        build.limit = troupe_envs.make(task_id).max_cycles  # the same time limit as ours
    return anchor_name, build


def single_table(task_ids: list[str], args: argparse.Namespace) -> list[dict]:
    rows = []
    columns = (f"{'task':28s}", f"{'ours steps/s':>12s}", f"{'anchor':>11s}", f"{'anchor steps/s':>14s}", "ours/anchor")
    header = "| " + " | ".join(columns) + " |"
    print(header)
    print("|" + "|".join("-" * (len(c)) for c in header.split("|")[1:-1]) + "|")
    for task_id in task_ids:
        anchor_name, build = _anchor(task_id, args.smaclite_cpp)
        time_ours(task_id, 0.2)  # warm-up
        if build is not None:
            time_anchor(anchor_name, build, 0.2)
        ours, anchor = [], []
        for _ in range(args.repeats):
            ours.append(time_ours(task_id, args.seconds))
            if build is not None:
                anchor.append(time_anchor(anchor_name, build, args.seconds))
        row = {"task": task_id, "ours_sps": statistics.median(ours)}
        if anchor:
            row.update(anchor=anchor_name, anchor_sps=statistics.median(anchor))
            row["ratio"] = row["ours_sps"] / row["anchor_sps"]
            tail = f"{anchor_name:>11s} | {row['anchor_sps']:14,.0f} | {row['ratio']:10.1f}x"
        else:
            missing = anchor_name or "none"
            tail = f"{missing + ' (missing)' if anchor_name else missing:>11s} | {'-':>14s} | {'-':>11s}"
        print(f"| {task_id:28s} | {row['ours_sps']:12,.0f} | {tail} |", flush=True)
        rows.append(row)
    return rows


def vector_table(task_ids: list[str], args: argparse.Namespace) -> list[dict]:
    """Anchor, our single env and our vector env at each size, timed in alternating rounds (medians)."""
    sizes = [int(n) for n in args.num_envs.split(",")]
    print(
        f"| {'task':26s} | anchor steps/s | ours single | "
        + " | ".join(f"{f'vec {n}':>11s}" for n in sizes)
        + f" | best/anchor | MiB at {sizes[-1]} |"
    )
    print("|" + "|".join("---" for _ in range(5 + len(sizes))) + "|")
    rows = []
    for task_id in task_ids:
        anchor_name, build = _anchor(task_id, args.smaclite_cpp)
        times: dict[str, list[float]] = {}
        for n in sizes:
            time_vector(task_id, n, 0.1)  # warm-up
        for _ in range(args.repeats):
            if build is not None:
                times.setdefault("anchor", []).append(time_anchor(anchor_name, build, args.seconds))
            times.setdefault("single", []).append(time_ours(task_id, args.seconds))
            for n in sizes:
                times.setdefault(f"vec {n}", []).append(time_vector(task_id, n, args.seconds))
        row = {"task": task_id, **{key: statistics.median(values) for key, values in times.items()}}
        row["memory_mib"] = vector_memory(task_id, sizes[-1]) / 2**20
        best = max(row[f"vec {n}"] for n in sizes)
        anchor_cell = f"{row['anchor']:14,.0f}" if "anchor" in row else f"{'-':>14s}"
        ratio = f"{best / row['anchor']:10.0f}x" if "anchor" in row else f"{'-':>11s}"
        print(
            f"| {task_id:26s} | {anchor_cell} | {row['single']:11,.0f} | "
            + " | ".join(f"{row[f'vec {n}']:11,.0f}" for n in sizes)
            + f" | {ratio} | {row['memory_mib']:9.1f} |",
            flush=True,
        )
        rows.append(row)
    return rows


if __name__ == "__main__":
    main()
