"""The registered MPE tasks (the paper's four scenarios, discrete actions, 25 steps).

The paper plays Adversary and Predator-Prey against opponents pretrained with
MADDPG (its appendix A.1): ``mpe/adversary-pt-v0`` (the adversary is a fixed
policy, the two good agents learn) and ``mpe/predator-prey-pt-v0`` (the prey
is fixed, the three predators learn).  The plain ids leave every agent to the
learner.
"""

from __future__ import annotations

from functools import partial
from typing import Any

from troupe_envs.mpe import parallel_env
from troupe_envs.registry import register

MPE_TASKS = (
    ("mpe/speaker-listener-v0", "speaker_listener", "a speaker guides a listener to a goal landmark"),
    ("mpe/spread-v0", "spread", "3 agents cover 3 landmarks without colliding"),
    ("mpe/adversary-v0", "adversary", "2 good agents hide the goal landmark from 1 adversary"),
    ("mpe/predator-prey-v0", "predator_prey", "3 predators chase 1 faster prey among 2 obstacles"),
)
PRETRAINED_TASKS = (
    ("mpe/adversary-pt-v0", "adversary", "adversary_0", "2 good agents against a pretrained adversary"),
    ("mpe/predator-prey-pt-v0", "predator_prey", "agent_0", "3 predators chase a pretrained prey"),
)


def pretrained_env(scenario: str, opponent: str, **kwargs: Any):
    """``scenario`` with ``opponent`` played by its shipped pretrained policy."""
    from troupe_envs.mpe.pretrained import load

    policy = load(scenario)
    if kwargs.get("continuous_actions"):
        policy = policy.one_hot  # the same move as a continuous action
    policies = {opponent: policy, **dict(kwargs.pop("opponent_policy", None) or {})}
    return parallel_env(scenario, opponent_policy=policies, **kwargs)


def register_mpe_tasks() -> None:
    for task_id, scenario, description in MPE_TASKS:
        paper = scenario in ("speaker_listener", "spread")
        register(
            task_id,
            partial(parallel_env, scenario),
            dict(max_cycles=25, continuous_actions=False),
            tags=("paper", "paper-later") if paper else ("variant",),
            description=description,
        )
    for task_id, scenario, opponent, description in PRETRAINED_TASKS:
        register(
            task_id,
            partial(pretrained_env, scenario, opponent),
            dict(max_cycles=25, continuous_actions=False),
            tags=("paper", "paper-later"),
            description=description,
        )
