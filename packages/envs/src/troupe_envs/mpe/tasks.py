"""The registered MPE tasks (the paper's four scenarios, discrete actions, 25 steps)."""

from __future__ import annotations

from functools import partial

from troupe_envs.mpe import parallel_env
from troupe_envs.registry import register

MPE_TASKS = (
    ("mpe/speaker-listener-v0", "speaker_listener", "a speaker guides a listener to a goal landmark"),
    ("mpe/spread-v0", "spread", "3 agents cover 3 landmarks without colliding"),
    ("mpe/adversary-v0", "adversary", "2 good agents hide the goal landmark from 1 adversary"),
    ("mpe/predator-prey-v0", "predator_prey", "3 predators chase 1 faster prey among 2 obstacles"),
)


def register_mpe_tasks() -> None:
    for task_id, scenario, description in MPE_TASKS:
        register(
            task_id,
            partial(parallel_env, scenario),
            dict(max_cycles=25, continuous_actions=False),
            tags=("paper", "paper-later"),
            description=description,
        )
