"""The registered MPE tasks (the paper's four scenarios, discrete actions, 25 steps).

The paper plays Adversary and Predator-Prey against opponents pretrained with
MADDPG (its appendix A.1): ``mpe/adversary-pt-v0`` (the adversary is a fixed
policy, the two good agents learn) and ``mpe/predator-prey-pt-v0`` (the prey
is fixed, the three predators learn).  Their ``opponent`` parameter picks the
fixed policy: ``"paper"`` (default), the actors EPyMARL shipped with the
paper, or ``"troupe"``, our own MADDPG actors.  The plain ids leave every
agent to the learner.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import partial

from troupe_envs._utils.family import Family
from troupe_envs.mpe import FAMILIES, SCENARIOS, MPEConfig, MPEEnv, MPEVectorEnv, Scenario
from troupe_envs.mpe.adversary import AdversaryConfig
from troupe_envs.mpe.predator_prey import PredatorPreyConfig
from troupe_envs.mpe.pretrained import Opponent, load
from troupe_envs.registry import register


@dataclass(frozen=True)
class AdversaryPTConfig(AdversaryConfig):
    """``mpe/adversary-pt-v0``: the adversary's parameters plus which pretrained adversary plays."""

    opponent: Opponent = "paper"


@dataclass(frozen=True)
class PredatorPreyPTConfig(PredatorPreyConfig):
    """``mpe/predator-prey-pt-v0``: predator-prey's parameters plus which pretrained prey plays."""

    opponent: Opponent = "paper"


PT_CONFIGS: dict[str, type[MPEConfig]] = {"adversary": AdversaryPTConfig, "predator_prey": PredatorPreyPTConfig}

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


def _pretrained_scenario(
    scenario: str, agent: str, config: AdversaryPTConfig | PredatorPreyPTConfig, task_id: str | None
) -> Scenario:
    """``scenario`` with ``agent`` played by the shipped ``config.opponent`` (unless ``opponent_policy`` names it)."""
    policies = dict(config.opponent_policy or {})
    pretrained = None if agent in policies else load(scenario, config.opponent)
    if pretrained is not None:
        policies = {agent: pretrained.continuous if config.continuous_actions else pretrained, **policies}
    played = SCENARIOS[scenario](dataclasses.replace(config, opponent_policy=policies))
    size = played.observation_sizes()[[a.name for a in played.agents].index(agent)]
    if pretrained is not None and size != pretrained.obs_dim:
        raise ValueError(
            f"{task_id or scenario}: the pretrained {agent} was trained on {pretrained.info.get('task')} and takes "
            f"{pretrained.obs_dim} observation values, but these parameters give it {size}; keep the scenario's "
            f"sizes or play {agent} with your own opponent_policy"
        )
    return played


def _against_pretrained(
    scenario: str,
    agent: str,
    config: AdversaryPTConfig | PredatorPreyPTConfig,
    render_mode: str | None = None,
    task_id: str | None = None,
) -> MPEEnv:
    """The single env of a ``-pt`` task."""
    return MPEEnv(_pretrained_scenario(scenario, agent, config, task_id), render_mode=render_mode, task_id=task_id)


def _vector_against_pretrained(
    scenario: str,
    agent: str,
    config: AdversaryPTConfig | PredatorPreyPTConfig,
    num_envs: int,
    render_mode: str | None = None,
    task_id: str | None = None,
    seed: int | None = None,
) -> MPEVectorEnv:
    """The vector env of a ``-pt`` task: the pretrained opponent acts for every copy in one forward pass."""
    played = _pretrained_scenario(scenario, agent, config, task_id)
    return MPEVectorEnv(played, num_envs, render_mode=render_mode, task_id=task_id, seed=seed, config=config)


def register_mpe_tasks() -> None:
    for task_id, scenario, description in MPE_TASKS:
        paper = scenario in ("speaker_listener", "spread")
        register(
            task_id,
            FAMILIES[scenario],
            dict(max_cycles=25, continuous_actions=False),
            tags=("paper", "paper-later") if paper else ("variant",),
            description=description,
        )
    for task_id, scenario, agent, description in PRETRAINED_TASKS:
        register(
            task_id,
            Family(
                PT_CONFIGS[scenario],
                partial(_against_pretrained, scenario, agent),
                vector=partial(_vector_against_pretrained, scenario, agent),
            ),
            dict(max_cycles=25, continuous_actions=False),
            tags=("paper", "paper-later"),
            description=description,
        )
