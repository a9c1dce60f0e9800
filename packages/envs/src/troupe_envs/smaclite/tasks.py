"""The registered SMAC-lite tasks: the paper's five maps and the later version's four."""

from __future__ import annotations

from troupe_envs.registry import register
from troupe_envs.smaclite import FAMILY, load_map

SMAC_TASKS = (
    ("3m", ("paper",)),
    ("8m", ("paper",)),
    ("2s3z", ("paper",)),
    ("3s5z", ("paper", "paper-later")),
    ("1c3s5z", ("paper",)),
    ("2s_vs_1sc", ("paper-later",)),
    ("3s_vs_5z", ("paper-later",)),
    ("corridor", ("paper-later",)),
    ("MMM2", ("paper-later",)),
)


def register_smaclite_tasks() -> None:
    for name, tags in SMAC_TASKS:
        spec = load_map(name)
        register(
            f"smaclite/{name}-v0",
            FAMILY,
            dict(map_name=name),
            tags=tags,
            description=f"{spec.description}; {spec.time_limit} steps",
        )
