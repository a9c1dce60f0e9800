"""The registered matrix games: the climbing game and the penalty game for k = 0, -25, -50, -75, -100."""

from __future__ import annotations

from troupe_envs.matrix import FAMILY
from troupe_envs.registry import register

PENALTIES = (0, 25, 50, 75, 100)


def register_matrix_tasks() -> None:
    tags = ("paper-later",)
    register(
        "matrix/climbing-v0",
        FAMILY,
        dict(game="climbing", max_cycles=25),
        tags=tags,
        description="the climbing game, 25 steps",
    )
    for k in PENALTIES:
        register(
            f"matrix/penalty-{k}-v0",
            FAMILY,
            dict(game="penalty", penalty=float(k), max_cycles=25),
            tags=tags,
            description=f"the penalty game with k = {-k}, 25 steps",
        )
