"""The registered LBF tasks: the paper's five and the later version's seven."""

from __future__ import annotations

from troupe_envs.lbf import FAMILY
from troupe_envs.registry import register

P, L = ("paper",), ("paper-later",)
# (id, field size, players, food, coop, partial sight, tags)
LBF_TASKS = (
    ("lbf/8x8-2p-3f-v0", 8, 2, 3, False, False, P),
    ("lbf/8x8-2p-2f-coop-v0", 8, 2, 2, True, False, P + L),
    ("lbf/8x8-3p-1f-coop-v0", 8, 3, 1, True, False, P),
    ("lbf/10x10-2p-8f-v0", 10, 2, 8, False, False, P),
    ("lbf/2s-8x8-2p-3f-v0", 8, 2, 3, False, True, P),
    ("lbf/2s-8x8-2p-2f-coop-v0", 8, 2, 2, True, True, L),
    ("lbf/10x10-3p-3f-v0", 10, 3, 3, False, False, L),
    ("lbf/2s-10x10-3p-3f-v0", 10, 3, 3, False, True, L),
    ("lbf/15x15-3p-5f-v0", 15, 3, 5, False, False, L),
    ("lbf/15x15-4p-3f-v0", 15, 4, 3, False, False, L),
    ("lbf/15x15-4p-5f-v0", 15, 4, 5, False, False, L),
)


def register_lbf_tasks() -> None:
    for task_id, size, players, food, coop, partial, tags in LBF_TASKS:
        view = "sight 2" if partial else "full view"
        register(
            task_id,
            FAMILY,
            dict(
                field_size=size,
                players=players,
                max_num_food=food,
                force_coop=coop,
                sight=2 if partial else size,
                max_cycles=50,
                min_player_level=1,
                max_player_level=2,
                min_food_level=1,
                max_food_level=None,
            ),
            tags=tags,
            description=f"{size}x{size} grid, {players} agents, {food} food, {view}"
            + (", cooperative food" if coop else ""),
        )
