"""The registered warehouse tasks: every size, agent count and difficulty of the original."""

from __future__ import annotations

from troupe_envs.registry import describe_variants, register
from troupe_envs.rware import FAMILY
from troupe_envs.rware.layout import Layout

SIZES = {"tiny": (1, 3), "small": (2, 3), "medium": (2, 5), "large": (3, 5)}  # shelf rows, shelf columns
DIFFICULTIES = {"-easy": 2.0, "": 1.0, "-hard": 0.5}  # request queue size per agent
AGENTS = range(1, 20)
PAPER = {"rware/tiny-2ag-v0", "rware/tiny-4ag-v0", "rware/small-2ag-v0"}
PAPER_LATER = {"rware/tiny-2ag-v0", "rware/tiny-4ag-v0", "rware/small-4ag-v0"}


def rware_task_id(size: str, n_agents: int, difficulty: str = "") -> str:
    return f"rware/{size}-{n_agents}ag{difficulty}-v0"


def register_rware_tasks() -> None:
    suffixes = sorted(DIFFICULTIES, key=len)  # "", "-easy", "-hard"
    queues = ", ".join(f"{suffix} {DIFFICULTIES[suffix]:g}".strip() for suffix in suffixes)
    # e.g. rware/{tiny,small,medium,large}-{1..19}ag{,-easy,-hard}-v0
    pattern = f"rware/{{{','.join(SIZES)}}}-{{{AGENTS[0]}..{AGENTS[-1]}}}ag{{{','.join(suffixes)}}}-v0"
    describe_variants("rware", f"{pattern} (floor, robots, requests per robot: {queues})")
    for size, (shelf_rows, shelf_columns) in SIZES.items():
        shelves = len(Layout.generate(shelf_columns, shelf_rows, 8).shelf_cells)
        for n_agents in AGENTS:
            for difficulty, per_agent in DIFFICULTIES.items():
                task_id = rware_task_id(size, n_agents, difficulty)
                queue = int(n_agents * per_agent)
                if not 1 <= queue < shelves:
                    continue  # registered by the original but broken there: no requests, or none to replace one
                tags = ("paper",) * (task_id in PAPER) + ("paper-later",) * (task_id in PAPER_LATER)
                register(
                    task_id,
                    FAMILY,
                    dict(
                        shelf_rows=shelf_rows,
                        shelf_columns=shelf_columns,
                        column_height=8,
                        n_agents=n_agents,
                        request_queue_size=queue,
                        sensor_range=1,
                        msg_bits=0,
                        max_cycles=500,
                        reward_type="individual",
                    ),
                    tags=tags or ("variant",),
                    description=f"{size} warehouse, {n_agents} robots, {queue} requests",
                )
